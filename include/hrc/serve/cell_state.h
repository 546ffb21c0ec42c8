// The cell state by name: the observation table's fields in physical units as a JSON object,
// the wire format between a cell controller and hrc_serve (docs/serving.md). The
// server normalizes it with the same table the twin uses, so a remote decision sees exactly the
// floats a local one does.
#ifndef HRC_SERVE_CELL_STATE_H_
#define HRC_SERVE_CELL_STATE_H_

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/env/env.h"
#include "hrc/env/observation.h"
#include "hrc/twin/process.h"

namespace hrc {

// A request the server refuses: `status` is the HTTP status (4xx), the message one line naming
// the field and the rule.
class RequestError : public std::runtime_error {
 public:
  RequestError(int status, const std::string& what) : std::runtime_error(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

// What the server's goal filter perceives of the human now (tracked mode): the perceived
// fields of the observation are built from it.
struct PerceivedHuman {
  TrackerView view;
  IntentEstimate intent;
};

// Returns the cell state a controller sends for the raw observation `raw` (ObsDim(mode) values,
// table order) as {field: [values]}: every field of mode's table except the perceived ones
// (IsPerceived), which the server fills from the session's tracker and goal filter.
nlohmann::json CellStateToJson(const Cell& cell, PerceptionMode mode, const double* raw);

// Returns the POST /v1/act body of `env`'s current decision under `mask`: its cell state by name
// (the raw values behind env.Observe()) and the mask. In tracked mode the caller adds the
// session that streams the env's perception (POST /v1/track).
nlohmann::json ActRequest(const Env& env, const ActionMask& mask);

// Returns the raw values (ObsDim(mode), table order; perceived fields 0) of the cell state
// `state`: every sent field of mode's table, each a list of its size of finite numbers,
// unclipped fields within their range. Throws RequestError (422) naming the field and the rule
// for anything else (a missing, unknown or perceived field, a bad value).
std::vector<double> RawFromCellState(const Cell& cell, PerceptionMode mode,
                                     const nlohmann::json& state);

// Returns the normalized observation of the cell state `state` (see RawFromCellState); in
// tracked mode the perceived fields come from `perceived` (required there).
Observation ObservationFromCellState(const Process& process, PerceptionMode mode,
                                     const nlohmann::json& state,
                                     const PerceivedHuman* perceived = nullptr);

// Returns the normalized observation of the raw values `raw` of a cell state (RawFromCellState),
// the perceived fields filled from `perceived` in tracked mode.
Observation ObservationFromRaw(const Process& process, PerceptionMode mode, std::vector<double> raw,
                               const PerceivedHuman* perceived = nullptr);

// Returns the line fields of line state `line` ({field: [values]}, the table's line group).
nlohmann::json LineToJson(const ProcessState& line, const Process& process);

// Returns the line state of the line fields in `line` (exactly the table's line group) with the
// numbers of `process` (the rest of the state as at an episode's start); `where` names the
// object in messages ("ticks[3].line"). A line field's value is read back into the variable it
// shows (the variable, the variable over a number such as a capacity, or a flag that the
// variable equals a number). Throws RequestError (422) for a missing, unknown or malformed
// field, a value that is not a whole count or a flag (0 or 1), or outside its variable's bounds.
ProcessState LineFromJson(const nlohmann::json& line, const Process& process,
                          const std::string& where);

// Returns the line state of the raw values `raw` of `mode` (see LineFromJson).
ProcessState LineFromRaw(PerceptionMode mode, const double* raw, const Process& process,
                         const std::string& where);

// Returns the action mask of `mask` (`num_actions` booleans or 0/1). Throws RequestError (422)
// for another length or type, or a mask without a valid action.
ActionMask ActionMaskFromJson(const nlohmann::json& mask, int num_actions);

// Returns the JSON schema of the cell state of `mode`: per field its group, size, range, whether
// it is clipped, and its meaning (with units); the perceived fields (filled by the server from
// POST /v1/track); and the action names in mask order.
nlohmann::json CellStateSchema(const Cell& cell, PerceptionMode mode);

}  // namespace hrc

#endif  // HRC_SERVE_CELL_STATE_H_
