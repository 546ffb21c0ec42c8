// Expressions of a cell description: the numeric conditions, effects and observation values its
// rows are written in (docs/cells.md#expressions). Pure logic: no MuJoCo, no YAML.
#ifndef HRC_TWIN_CELL_EXPR_H_
#define HRC_TWIN_CELL_EXPR_H_

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hrc {

// Thrown for a malformed expression; the message says what is wrong at which character.
class ExprError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a name in an expression stands for.
struct ExprName {
  enum Kind { kUnknown, kFluent, kParameter, kConstant } kind = kUnknown;
  int index = 0;     // kFluent, kParameter: the row
  double value = 0;  // kConstant: e.g. a part's index, `none` (-1)
};

// Resolves a name while an expression is parsed.
using NameLookup = std::function<ExprName(const std::string& name)>;

// One compiled expression: a postfix program over doubles. Fluents are the line's integer
// state, parameters the cell's numbers (folded into constants by Bind). Comparisons give 1 or
// 0; `a / b` is 0 when b is 0; max(a, b) and min(a, b) are the only functions.
class Expr {
 public:
  enum class Op : unsigned char {
    kConst,
    kFluent,
    kParameter,
    kAdd,
    kSub,
    kMul,
    kDiv,
    kNeg,
    kMax,
    kMin,
    kLt,
    kLe,
    kEq,
    kNe,
    kGe,
    kGt
  };
  struct Step {
    Op op;
    int index;     // kFluent, kParameter
    double value;  // kConst
  };

  Expr() = default;

  // Parses `text`. Throws ExprError naming the position and the unknown or misplaced name.
  static Expr Parse(const std::string& text, const NameLookup& lookup);

  // Returns a copy with every parameter replaced by its value in `parameters`.
  Expr Bind(const std::vector<double>& parameters) const;

  // Returns the value for the fluents `fluents` (after Bind).
  double Eval(const int* fluents) const;

  // Returns whether the expression reads a fluent, a parameter, or uses division.
  bool ReadsFluents() const;
  bool Divides() const;
  // Appends the fluents the expression reads to `out`.
  void Fluents(std::vector<int>* out) const;
  // Returns the expression as written.
  const std::string& text() const { return text_; }
  bool empty() const { return steps_.empty(); }
  const std::vector<Step>& steps() const { return steps_; }

 private:
  std::vector<Step> steps_;
  std::string text_;
};

// The largest stack an expression may need (nesting depth), checked at parse.
inline constexpr int kMaxExprStack = 24;

}  // namespace hrc

#endif  // HRC_TWIN_CELL_EXPR_H_
