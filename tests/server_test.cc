#include "hrc/serve/server.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "hrc/env/env.h"
#include "hrc/learner/ppo.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/track_session.h"
#include "test_util.h"

namespace hrc {
namespace {

const std::string kPolicy = std::string(HRC_SOURCE_DIR) + "/docs/runs/proactive";
const std::string kTrackedPolicy = std::string(HRC_SOURCE_DIR) + "/docs/runs/tracked";

// a server on a free loopback port, listening on its own thread
class Running {
 public:
  explicit Running(ServerOptions o = {}, const Config& config = hrc_test::MakeConfig()) {
    if (o.policy.empty()) o.policy = kPolicy;
    o.port = 0;
    server = std::make_unique<PolicyServer>(config, o);
    thread = std::thread([this] { server->Listen(); });
    port = server->WaitUntilListening();
  }
  ~Running() {
    server->Stop();
    thread.join();
  }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_tcp_nodelay(true);
    return c;
  }
  std::unique_ptr<PolicyServer> server;
  std::thread thread;
  int port = 0;
};

// a valid act request: the cell state of a fresh episode
nlohmann::json GoodRequest() {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  ResetResult r = env.Reset(3);
  return ActRequest(env, r.action_mask);
}

// posts `body` to /v1/act; returns status and the error line (or the reply)
std::pair<int, std::string> Post(httplib::Client& c, const std::string& body,
                                 const std::string& path = "/v1/act") {
  httplib::Result r = c.Post(path.c_str(), body, "application/json");
  if (!r) return {-1, httplib::to_string(r.error())};
  nlohmann::json j = nlohmann::json::parse(r->body, nullptr, false);
  if (j.is_object() && j.contains("error")) return {r->status, j["error"].get<std::string>()};
  return {r->status, r->body};
}

class ServerTest : public hrc_test::MujocoTest {};

TEST_F(ServerTest, ActAnswersAsTheLocalPolicyDoes) {
  Running s;
  httplib::Client c = s.Client();
  const nlohmann::json request = GoodRequest();
  auto [status, body] = Post(c, request.dump());
  ASSERT_EQ(status, 200) << body;
  nlohmann::json reply = nlohmann::json::parse(body);
  // the same decision locally
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), hrc_test::MakeConfig());
  ResetResult r = env.Reset(3);
  std::unique_ptr<Policy> local = TrainedPolicyFactory(kPolicy)();
  EXPECT_EQ(reply["action"].get<int>(), local->Act(env, r.obs, r.action_mask));
  EXPECT_EQ(reply["action_name"].get<std::string>(),
            DefaultCell()->ActionName(reply["action"].get<int>()));
  double total = 0;
  for (int a = 0; a < kNumActions; ++a) {
    const double p = reply["probabilities"][a].get<double>();
    if (!r.action_mask[a]) {
      EXPECT_EQ(p, 0);
    }
    total += p;
  }
  EXPECT_NEAR(total, 1, 1e-6);
  EXPECT_NEAR(reply["value"].get<double>(), *local->Value(r.obs), 1e-6);
  EXPECT_EQ(reply["policy"].get<std::string>(), s.server->policy_id());
  EXPECT_GE(reply["server_time_ms"].get<double>(), 0);
}

TEST_F(ServerTest, EveryBadRequestGetsItsStatusAndTheNextGoodOneSucceeds) {
  ServerOptions o;
  o.max_body_bytes = 8192;
  Running s(o);
  httplib::Client c = s.Client();
  const nlohmann::json good = GoodRequest();
  auto with = [&](auto edit) {
    nlohmann::json j = good;
    edit(j);
    return j.dump();
  };
  struct Case {
    std::string name, body;
    int status;
    std::string words;
  };
  const std::vector<Case> cases = {
      {"malformed JSON", "{\"state\": [1, 2", 400, "malformed JSON"},
      {"not an object", "[1, 2]", 400, "must be a JSON object"},
      {"missing state", with([](nlohmann::json& j) { j.erase("state"); }), 422,
       "field 'state': missing"},
      {"missing field", with([](nlohmann::json& j) { j["state"].erase("feeder_level"); }), 422,
       "field 'state.feeder_level': missing"},
      {"unknown field", with([](nlohmann::json& j) { j["state"]["colour"] = {1}; }), 422,
       "field 'state.colour': unknown"},
      {"unknown top-level field", with([](nlohmann::json& j) { j["hurry"] = true; }), 422,
       "field 'hurry': unknown"},
      {"wrong size", with([](nlohmann::json& j) {
         j["state"]["tcp_position"] = {0.1, 0.2};
       }),
       422, "field 'state.tcp_position': expected a list of 3 number(s)"},
      {"out of range", with([](nlohmann::json& j) { j["state"]["rail_position"] = {9.0}; }), 422,
       "field 'state.rail_position[0]' = 9: outside its range [-1.7, 1.7]"},
      {"NaN as text", with([](nlohmann::json& j) { j["state"]["rail_position"] = {"NaN"}; }), 422,
       "field 'state.rail_position[0]': expected a number"},
      {"NaN literal", "{\"state\": {\"rail_position\": [NaN]}, \"action_mask\": []}", 400,
       "malformed JSON"},
      {"mask length", with([](nlohmann::json& j) {
         j["action_mask"] = {true, false};
       }),
       422, "field 'action_mask': expected a list of " + std::to_string(kNumActions) + " booleans"},
      {"no valid action", with([](nlohmann::json& j) {
         j["action_mask"] = nlohmann::json::array();
         for (int a = 0; a < kNumActions; ++a) j["action_mask"].push_back(false);
       }),
       422, "field 'action_mask': no valid action"},
      {"body over the limit", std::string(9000, ' '), 413, "body over the limit of 8192 bytes"},
  };
  for (const Case& k : cases) {
    auto [status, what] = Post(c, k.body);
    EXPECT_EQ(status, k.status) << k.name << ": " << what;
    EXPECT_NE(what.find(k.words), std::string::npos) << k.name << ": " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << k.name << ": one line";
    auto [ok, body] = Post(c, good.dump());
    EXPECT_EQ(ok, 200) << "after " << k.name << ": " << body;
  }
  EXPECT_EQ(c.Get("/v1/nothing")->status, 404);
  EXPECT_EQ(c.Get("/v1/act")->status, 405);
  // the errors are counted
  const std::string metrics = c.Get("/v1/metrics")->body;
  EXPECT_NE(metrics.find("hrc_requests_total{endpoint=\"/v1/act\",status=\"422\"} 9"),
            std::string::npos)
      << metrics;
  // the act latency as a Prometheus histogram: cumulative buckets ending in +Inf = _count, which
  // counts every successful act request (monotonic, no window), and a _sum
  const long acts = static_cast<long>(cases.size());  // one good request after each case
  EXPECT_NE(metrics.find("# TYPE hrc_act_latency_seconds histogram"), std::string::npos);
  EXPECT_NE(metrics.find("hrc_act_latency_seconds_bucket{le=\"+Inf\"} " + std::to_string(acts)),
            std::string::npos)
      << metrics;
  EXPECT_NE(metrics.find("hrc_act_latency_seconds_count " + std::to_string(acts)),
            std::string::npos);
  EXPECT_NE(metrics.find("hrc_act_latency_seconds_sum "), std::string::npos);
  long previous = 0;
  for (size_t at = metrics.find("hrc_act_latency_seconds_bucket{"); at != std::string::npos;
       at = metrics.find("hrc_act_latency_seconds_bucket{", at + 1)) {
    const long n = std::stol(metrics.substr(metrics.find("} ", at) + 2));
    EXPECT_GE(n, previous) << "buckets are cumulative";
    previous = n;
  }
}

TEST_F(ServerTest, SlowClientIsDroppedAndOthersAreServed) {
  ServerOptions o;
  o.read_timeout_s = 0.3;
  Running s(o);
  // a client that opens a request and never finishes it
  httplib::Client slow("127.0.0.1", s.port);
  std::thread stalled([&] {
    httplib::Headers h = {{"Content-Length", "1000"}};
    slow.set_read_timeout(2, 0);
    slow.Post("/v1/act", h, std::string(10, '{'), "application/json");
  });
  httplib::Client c = s.Client();
  auto [status, body] = Post(c, GoodRequest().dump());
  EXPECT_EQ(status, 200) << body;
  stalled.join();
}

TEST_F(ServerTest, ReloadUnderLoadLosesNoRequest) {
  // a second checkpoint to swap in: the same policy in another file
  const std::string other = testing::TempDir() + "/server_test_other.pt";
  std::filesystem::copy_file(CheckpointPath(kPolicy), other,
                             std::filesystem::copy_options::overwrite_existing);
  Running s;
  const std::string body = GoodRequest().dump();
  std::atomic<int> ok{0}, failed{0};
  std::atomic<bool> done{false};
  std::vector<std::thread> clients;
  for (int k = 0; k < 4; ++k) {
    clients.emplace_back([&] {
      httplib::Client c = s.Client();
      while (!done) {
        auto [status, reply] = Post(c, body);
        (status == 200 ? ok : failed)++;
      }
    });
  }
  httplib::Client admin = s.Client();
  std::vector<std::string> ids;
  for (int r = 0; r < 10; ++r) {
    const std::string to = r % 2 ? kPolicy : other;
    auto [status, reply] = Post(admin, nlohmann::json{{"policy", to}}.dump(), "/v1/reload");
    EXPECT_EQ(status, 200) << reply;
    ids.push_back(s.server->policy_id());
  }
  // a reload that fails leaves the policy being served
  auto [bad, what] = Post(admin, "{\"policy\": \"/no/such/run\"}", "/v1/reload");
  EXPECT_EQ(bad, 422);
  EXPECT_NE(what.find("reload refused, still serving"), std::string::npos) << what;
  done = true;
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_GT(ok.load(), 10);
  EXPECT_EQ(ids.back(), s.server->policy_id());
  EXPECT_NE(ids[0].substr(0, ids[0].find('@')), ids[1].substr(0, ids[1].find('@')));
}

TEST_F(ServerTest, TokenIsRequiredWhereConfigured) {
  ServerOptions o;
  o.token = "s3cret";
  Running s(o);
  httplib::Client c = s.Client();
  EXPECT_EQ(c.Get("/v1/health")->status, 401);
  httplib::Headers h = {{"Authorization", "Bearer s3cret"}};
  EXPECT_EQ(c.Get("/v1/health", h)->status, 200);
  // binding beyond loopback without a token is refused
  ServerOptions open;
  open.policy = kPolicy;
  open.host = "0.0.0.0";
  EXPECT_THROW(PolicyServer(hrc_test::MakeConfig(), open), std::invalid_argument);
}

TEST_F(ServerTest, SchemaListsTheTableFieldsAndActions) {
  Running s;
  httplib::Client c = s.Client();
  nlohmann::json schema = nlohmann::json::parse(c.Get("/v1/schema")->body);
  EXPECT_EQ(schema["layout"], "oracle");
  EXPECT_EQ(schema["fields"].size(), ObservationTable(PerceptionMode::kOracle).size());
  EXPECT_EQ(schema["fields"][0]["name"], "tcp_position");
  EXPECT_EQ(schema["actions"].size(), static_cast<size_t>(kNumActions));
}

TEST_F(ServerTest, SeedPolicyDecidesFromTheCellStateAlone) {
  // an untrained checkpoint of the seed layout: the server answers as the local policy does
  const Config config = hrc_test::MakeConfig({"perception.mode=seed"});
  const std::string file = testing::TempDir() + "/server_test_seed.pt";
  PpoTrainer(config.learner, ObsDim(PerceptionMode::kSeed), kNumActions, 3, "seed")
      .Save(file, nullptr);
  ServerOptions o;
  o.policy = file;
  Running s(o, config);
  httplib::Client c = s.Client();
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  ResetResult r = env.Reset(6);
  const nlohmann::json act = ActRequest(env, r.action_mask);
  EXPECT_FALSE(act["state"].contains("activity"));
  auto [ok, reply] = Post(c, act.dump());
  ASSERT_EQ(ok, 200) << reply;
  std::unique_ptr<Policy> local = TrainedPolicyFactory(file, false, PerceptionMode::kSeed)();
  EXPECT_EQ(nlohmann::json::parse(reply)["action"].get<int>(),
            local->Act(env, r.obs, r.action_mask));
  // the schema and health name the layout; nothing is perceived, there are no sessions
  nlohmann::json schema = nlohmann::json::parse(c.Get("/v1/schema")->body);
  EXPECT_EQ(schema["layout"], "seed");
  EXPECT_EQ(schema["fields"].size(), ObservationTable(PerceptionMode::kSeed).size());
  EXPECT_FALSE(schema.contains("perceived"));
  EXPECT_EQ(nlohmann::json::parse(c.Get("/v1/health")->body)["layout"], "seed");
  auto [conflict, message] = Post(c, "{\"session\": \"cell-1\"}", "/v1/track");
  EXPECT_EQ(conflict, 409);
  EXPECT_NE(message.find("observes in seed mode"), std::string::npos) << message;
  // an oracle request (with the task) is refused, naming the field
  auto [refused, why] = Post(c, GoodRequest().dump());
  EXPECT_EQ(refused, 422);
  EXPECT_NE(why.find("field 'state.activity': unknown"), std::string::npos) << why;
  // an oracle-layout server refuses the seed checkpoint
  ServerOptions wrong;
  wrong.policy = file;
  EXPECT_THROW(PolicyServer(hrc_test::MakeConfig(), wrong), CheckpointError);
}

TEST_F(ServerTest, TrackedPolicyDecidesFromItsSessionsGoalFilter) {
  const Config config = hrc_test::MakeConfig({"perception.mode=tracked"});
  ServerOptions o;
  o.policy = kTrackedPolicy;
  Running s(o, config);
  httplib::Client c = s.Client();
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  ResetResult r = env.Reset(6);
  nlohmann::json act = ActRequest(env, r.action_mask);
  // a decision needs a started session
  auto [missing, what] = Post(c, act.dump());
  EXPECT_EQ(missing, 422);
  EXPECT_NE(what.find("field 'session': missing"), std::string::npos) << what;
  act["session"] = "cell-1";
  auto [unknown, why] = Post(c, act.dump());
  EXPECT_EQ(unknown, 404);
  EXPECT_NE(why.find("session 'cell-1': unknown or expired"), std::string::npos) << why;
  auto [bad, text] = Post(c, "{\"session\": \"cell-1\", \"start\": [", "/v1/track");
  EXPECT_EQ(bad, 400) << text;
  const nlohmann::json start = {{"session", "cell-1"}, {"start", TrackStartToJson(env)}};
  auto [started, estimate] = Post(c, start.dump(), "/v1/track");
  ASSERT_EQ(started, 200) << estimate;
  const nlohmann::json e = nlohmann::json::parse(estimate);
  // the filter's prior at the start: the human leaves the desk for one of the other zones
  double total = 0;
  for (const auto& [zone, p] : e["estimate"]["zone_posterior"].items()) total += p.get<double>();
  EXPECT_NEAR(total, 1, 1e-9);
  EXPECT_EQ(e["estimate"]["zone_posterior"].size(), static_cast<size_t>(kNumHumanZones));
  EXPECT_LT(e["estimate"]["zone_posterior"]["desk"].get<double>(), 1e-3);
  // the decision the local policy takes
  auto [ok, reply] = Post(c, act.dump());
  ASSERT_EQ(ok, 200) << reply;
  std::unique_ptr<Policy> local =
      TrainedPolicyFactory(kTrackedPolicy, false, PerceptionMode::kTracked)();
  EXPECT_EQ(nlohmann::json::parse(reply)["action"].get<int>(),
            local->Act(env, r.obs, r.action_mask));
  // the schema names what the server fills itself; health counts the session
  nlohmann::json schema = nlohmann::json::parse(c.Get("/v1/schema")->body);
  EXPECT_EQ(schema["layout"], "tracked");
  EXPECT_EQ(schema["perceived"][0]["name"], "measured_position");
  EXPECT_EQ(nlohmann::json::parse(c.Get("/v1/health")->body)["sessions"], 1);
  EXPECT_NE(c.Get("/v1/metrics")->body.find("hrc_sessions 1"), std::string::npos);
  // an oracle-mode server has no sessions
  Running oracle;
  httplib::Client o2 = oracle.Client();
  auto [conflict, message] = Post(o2, start.dump(), "/v1/track");
  EXPECT_EQ(conflict, 409);
  EXPECT_NE(message.find("oracle mode"), std::string::npos) << message;
}

}  // namespace
}  // namespace hrc
