// The cell state by name: the observation table's fields in physical units as a JSON object,
// the wire format between a cell controller and hrc_serve (README "Deploying to a cell"). The
// server normalizes it with the same table the twin uses, so a remote decision sees exactly the
// floats a local one does.
#ifndef HRC_CELL_STATE_H_
#define HRC_CELL_STATE_H_

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "hrc/actions.h"
#include "hrc/config.h"
#include "hrc/env.h"
#include "hrc/observation.h"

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

// Returns the raw observation `raw` (ObsDim(mode) values, table order) as {field: [values]}.
nlohmann::json CellStateToJson(PerceptionMode mode, const double* raw);

// Returns the POST /v1/act body of `env`'s current decision under `mask`: its cell state by name
// (the raw values behind env.Observe()) and the mask.
nlohmann::json ActRequest(const Env& env, const ActionMask& mask);

// Returns the normalized observation of the cell state `state` ({field: [values]}, every field
// of mode's table, each a list of its size of finite numbers, unclipped fields within their
// range). Throws RequestError (422) naming the field and the rule for anything else.
Observation ObservationFromCellState(PerceptionMode mode, const nlohmann::json& state);

// Returns the action mask of `mask` (kNumActions booleans or 0/1). Throws RequestError (422)
// for another length or type, or a mask without a valid action.
ActionMask ActionMaskFromJson(const nlohmann::json& mask);

// Returns the JSON schema of the cell state of `mode`: per field its group, size, range, whether
// it is clipped, and its meaning (with units); and the action names in mask order.
nlohmann::json CellStateSchema(PerceptionMode mode);

}  // namespace hrc

#endif  // HRC_CELL_STATE_H_
