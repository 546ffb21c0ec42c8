#include "hrc/remote_policy.h"

#include <httplib.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hrc/cell_state.h"
#include "hrc/observation.h"

namespace hrc {
namespace {

class RemotePolicy : public Policy {
 public:
  RemotePolicy(const std::string& url, const std::string& token)
      : url_(url), token_(token), client_(url) {
    client_.set_keep_alive(true);
    client_.set_tcp_nodelay(true);  // no Nagle delay between a request's header and body
    client_.set_read_timeout(30, 0);
  }

  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override {
    const Config& config = env.twin().config();
    if (config.perception.mode != PerceptionMode::kOracle) {
      throw std::runtime_error(
          "--remote: only oracle-mode policies are served (hrc_serve has "
          "no per-session goal filter yet)");
    }
    (void)obs;  // the server rebuilds it from the raw values behind it
    const nlohmann::json body = ActRequest(env, mask);
    httplib::Headers headers;
    if (!token_.empty()) headers.emplace("Authorization", "Bearer " + token_);
    httplib::Result res = client_.Post("/v1/act", headers, body.dump(), "application/json");
    if (!res) {
      throw std::runtime_error("--remote " + url_ + ": no answer (" +
                               httplib::to_string(res.error()) + ")");
    }
    nlohmann::json reply = nlohmann::json::parse(res->body, nullptr, false);
    if (res->status != 200) {
      const std::string what = reply.is_object() && reply.contains("error")
                                   ? reply["error"].get<std::string>()
                                   : res->body;
      throw std::runtime_error("--remote " + url_ + ": HTTP " + std::to_string(res->status) + ": " +
                               what);
    }
    if (!reply.is_object() || !reply.contains("action") || !reply["action"].is_number_integer()) {
      throw std::runtime_error("--remote " + url_ + ": the answer holds no action");
    }
    const int action = reply["action"].get<int>();
    if (action < 0 || action >= kNumActions || !mask[action]) {
      throw std::runtime_error("--remote " + url_ + ": the server chose invalid action " +
                               std::to_string(action));
    }
    return action;
  }

 private:
  std::string url_, token_;
  httplib::Client client_;
};

}  // namespace

PolicyFactory RemotePolicyFactory(const std::string& url, const std::string& token) {
  return [url, token] { return std::make_unique<RemotePolicy>(url, token); };
}

}  // namespace hrc
