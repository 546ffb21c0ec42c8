// A policy that asks a running hrc_serve for every decision (hrc_eval --remote): the twin runs
// locally, the server sees only the cell state by name and the action mask.
#ifndef HRC_SERVE_REMOTE_POLICY_H_
#define HRC_SERVE_REMOTE_POLICY_H_

#include <string>

#include "hrc/env/policy.h"

namespace hrc {

// Returns a factory of policies that send each decision's cell state (the observation table's
// raw values, CellStateToJson) and mask to `url` (http://HOST:PORT) with bearer `token` (""
// for none), and act as the server answers. In tracked mode each policy is a cell session: it
// streams the twin's tracker output of every tick (Env::perception_log) to POST /v1/track
// before each decision, as a cell controller streams its tracker's. A malformed `url` (no
// http:// scheme, another scheme, no host, a port that is not an integer in [1, 65535], anything
// after the port but one '/') throws ConfigError at once, naming the URL and the expected form;
// a failed request throws std::runtime_error naming the URL and the server's message.
PolicyFactory RemotePolicyFactory(const std::string& url, const std::string& token = "");

}  // namespace hrc

#endif  // HRC_SERVE_REMOTE_POLICY_H_
