// Process state and rules of a cell's line, as its description writes them
// (docs/DESIGN.md#process-rules, docs/cells.md): the state is the description's integer
// variables, an action's validity its variants' conditions, its effects their visits'
// assignments. Pure logic: no MuJoCo.
#ifndef HRC_TWIN_PROCESS_H_
#define HRC_TWIN_PROCESS_H_

#include <array>
#include <memory>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/twin/cell.h"

namespace hrc {

// Valid actions: entry a for action a of the cell (num_actions of them; the rest false).
using ActionMask = std::array<bool, kMaxActions>;

// The logical state of the line: the cell's state variables (Cell::fluents), the mounted tool
// first. Objects in the scene are drawn from it.
struct ProcessState {
  std::array<int, kMaxFluents> v{};

  int tool() const { return v[0]; }
  bool operator==(const ProcessState&) const = default;
};

template <typename V>
void Fields(V& v, ProcessState& s) {
  v(s.v);
}

// The order's work still to do, per reward key (kRewardKeys: pieces, boxes, crates).
struct WorkLeft {
  std::array<int, kRewardKeys.size()> left{};
};

// The description's rows with the configuration's numbers bound into them.
struct BoundVariant {
  std::vector<Expr> when;
  std::vector<std::vector<EffectGroup>> effects;  // per visit
};

// Applies a cell's process rules to a ProcessState. Immutable; safe to share between threads.
class Process {
 public:
  // The process of `cell` with the numbers of `config` (and, for parameters bound to human.*
  // keys, `human`). Throws CellError if an initial value lies outside its variable's bounds.
  Process(std::shared_ptr<const Cell> cell, const ProcessConfig& config,
          const HumanConfig& human = HumanConfig());
  // The palletizing cell's process.
  explicit Process(const ProcessConfig& config);

  // Returns the initial state of an episode.
  ProcessState Initial() const;

  // Returns whether `action` may start in `state` with the given mounted `tool` (the action's
  // tool and its variants' conditions).
  bool Valid(const ProcessState& state, int action, int tool) const;

  // Returns the variant of `action` that runs in `state` (the first valid one; 0 if none is).
  int Variant(const ProcessState& state, int action) const;

  // Returns the validity mask for the mounted tool.
  ActionMask Mask(const ProcessState& state) const;

  // Returns whether any productive action is valid with `tool`.
  bool AnyProductive(const ProcessState& state, int tool) const;

  // Returns whether a productive action is valid with some tool other than the mounted one.
  bool AnyProductiveWithOtherTool(const ProcessState& state) const;

  // Returns the work the order still needs in `state`.
  WorkLeft Remaining(const ProcessState& state) const;

  // Returns the counts the rewards read (reward key order; 0 for a key the cell does not name).
  std::array<int, kRewardKeys.size()> Counts(const ProcessState& state) const;

  // Returns whether the whole order is done.
  bool OrderComplete(const ProcessState& state) const;

  // Returns the fraction of the order done, in [0, 1] (the rewards marked `progress`).
  double Progress(const ProcessState& state) const;

  // Applies the effects of visit `visit` of `variant` of `action` (at the end of its dwell).
  void ApplyVisit(ProcessState* state, int action, int variant, int visit) const;

  // Applies effect groups bound to this process's numbers (a human task's, Human binds them).
  void Apply(const std::vector<EffectGroup>& effects, ProcessState* state) const;

  // Returns whether every condition of `when` holds in `state`.
  static bool Holds(const std::vector<Expr>& when, const ProcessState& state);

  // Returns `e` with the cell's parameters bound to this process's numbers.
  Expr Bind(const Expr& e) const { return e.Bind(parameters_); }
  std::vector<EffectGroup> Bind(const std::vector<EffectGroup>& effects) const;

  // Returns the bound value of observation row `row`'s value `i` in `state`.
  double ObservationValue(const ProcessState& state, int row, int i) const {
    return observation_[row][i].Eval(state.v.data());
  }
  // Returns the bound value of display row `row` (`shown`: its shown expression) in `state`.
  double DisplayValue(const ProcessState& state, int row, int which) const {
    return display_[row][which].Eval(state.v.data());
  }

  int num_actions() const { return cell_->num_actions(); }
  const Cell& cell() const { return *cell_; }
  const std::shared_ptr<const Cell>& cell_ptr() const { return cell_; }
  const ProcessConfig& config() const { return config_; }
  const std::vector<double>& parameters() const { return parameters_; }
  // The bound bounds of variable `f`.
  int lo(int f) const { return lo_[f]; }
  int hi(int f) const { return hi_[f]; }

 private:
  std::shared_ptr<const Cell> cell_;
  ProcessConfig config_;
  std::vector<double> parameters_;
  std::vector<std::vector<BoundVariant>> actions_;  // per action, per variant
  std::vector<Expr> complete_;
  std::vector<Expr> counts_, totals_;  // per reward key (empty: none)
  std::array<bool, kRewardKeys.size()> progress_{};
  std::vector<std::vector<Expr>> observation_;
  std::vector<std::array<Expr, 3>> display_;  // value, shown, colour
  std::vector<int> lo_, hi_, initial_;
  std::array<int, kRewardKeys.size()> total_{};
};

// Returns the numbers of `cell`'s parameters for `config` and `human` (a parameter bound to a
// key reads it, the others have their own value).
std::vector<double> BindParameters(const Cell& cell, const ProcessConfig& config,
                                   const HumanConfig& human);

}  // namespace hrc

#endif  // HRC_TWIN_PROCESS_H_
