#include "hrc/serve/remote_policy.h"

#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "hrc/base/config.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/ppo.h"
#include "hrc/serve/server.h"
#include "test_util.h"

namespace hrc {
namespace {

const std::string kPolicy = std::string(HRC_SOURCE_DIR) + "/docs/runs/proactive";

class RemotePolicyTest : public hrc_test::MujocoTest {};

// evaluates `policy` locally and through a server on loopback, `episodes` from seed 1000000
std::pair<EvalResult, EvalResult> LocalAndRemote(const Config& config, const std::string& policy,
                                                 int episodes) {
  ServerOptions o;
  o.policy = policy;
  o.port = 0;
  PolicyServer server(config, o);
  std::thread listener([&] { server.Listen(); });
  const int port = server.WaitUntilListening();
  const std::string url = "http://127.0.0.1:" + std::to_string(port);
  EvalResult local =
      Evaluate(config, "local", TrainedPolicyFactory(policy, false, config.perception.mode),
               episodes, 1000000, 2);
  EvalResult remote = Evaluate(config, "remote", RemotePolicyFactory(url), episodes, 1000000, 2);
  server.Stop();
  listener.join();
  return {local, remote};
}

TEST_F(RemotePolicyTest, RemoteEvaluationEqualsLocalEvaluation) {
  const Config config = hrc_test::MakeConfig({"env.time_limit_min=20"});
  auto [local, remote] = LocalAndRemote(config, kPolicy, 3);
  ASSERT_EQ(remote.episodes.size(), local.episodes.size());
  for (size_t i = 0; i < local.episodes.size(); ++i) {
    EXPECT_EQ(remote.episodes[i].decisions, local.episodes[i].decisions);
    EXPECT_EQ(remote.episodes[i].halts, local.episodes[i].halts);
    EXPECT_EQ(remote.episodes[i].sim_s, local.episodes[i].sim_s);
    EXPECT_EQ(remote.episodes[i].episode_return, local.episodes[i].episode_return);
  }
  EXPECT_GT(local.episodes[0].decisions, 50);
  // every statistic the evaluation reports, the same: the remote run made the same decisions
  local.policy = remote.policy;
  local.wall_s = remote.wall_s = 0;
  EXPECT_EQ(ToJson(remote), ToJson(local));
}

TEST_F(RemotePolicyTest, RemoteTrackedEvaluationEqualsLocalEvaluation) {
  // the server's goal filters see only what each episode's tracker streams
  const Config config = hrc_test::MakeConfig({"env.time_limit_min=20", "perception.mode=tracked"});
  auto [local, remote] =
      LocalAndRemote(config, std::string(HRC_SOURCE_DIR) + "/docs/runs/tracked", 3);
  EXPECT_GT(local.episodes[0].decisions, 50);
  local.policy = remote.policy;
  local.wall_s = remote.wall_s = 0;
  EXPECT_EQ(ToJson(remote), ToJson(local));
}

TEST_F(RemotePolicyTest, ALayoutMismatchIsNamedBeforeAnyDecision) {
  ServerOptions o;
  o.policy = kPolicy;  // oracle
  o.port = 0;
  PolicyServer server(hrc_test::MakeConfig(), o);
  std::thread listener([&] { server.Listen(); });
  const std::string url = "http://127.0.0.1:" + std::to_string(server.WaitUntilListening());
  const Config tracked = hrc_test::MakeConfig({"env.time_limit_min=2", "perception.mode=tracked"});
  try {
    Evaluate(tracked, "remote", RemotePolicyFactory(url), 1, 1, 1);
    ADD_FAILURE() << "evaluated against a server of another layout";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("serves a policy observing layout 'oracle', this "
                                         "evaluation observes 'tracked': set "
                                         "perception.mode=oracle"),
              std::string::npos)
        << e.what();
  }
  server.Stop();
  listener.join();
}

TEST_F(RemotePolicyTest, AnUnreachableServerIsNamed) {
  const Config config = hrc_test::MakeConfig({"env.time_limit_min=2"});
  try {
    Evaluate(config, "remote", RemotePolicyFactory("http://127.0.0.1:1"), 1, 1, 1);
    ADD_FAILURE() << "evaluated without a server";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("--remote http://127.0.0.1:1: no answer"),
              std::string::npos)
        << e.what();
  }
}

TEST(RemotePolicyUrlTest, AMalformedUrlIsBadInputAtOnce) {
  auto error = [](const std::string& url) -> std::string {
    try {
      RemotePolicyFactory(url);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error("127.0.0.1:8080"),
            "--remote '127.0.0.1:8080': expected a URL of the form http://HOST:PORT (no scheme: "
            "it starts with http://)");
  EXPECT_EQ(error("http://127.0.0.1:65536"),
            "--remote 'http://127.0.0.1:65536': expected a URL of the form http://HOST:PORT (port "
            "'65536' is not an integer in [1, 65535])");
  EXPECT_NE(error("http://h:+80").find("port '+80'"), std::string::npos);
  EXPECT_NE(error("http://h:1234567890123").find("port '1234567890123'"), std::string::npos);
  EXPECT_NE(error("https://h:443").find("scheme 'https': hrc_serve speaks plain http"),
            std::string::npos);
  EXPECT_NE(error("http://[fe80::g]:80").find("is not an IPv6 address"), std::string::npos);
  EXPECT_NE(error("http://h_1:80").find("host 'h_1' is not a name or an address"),
            std::string::npos);
  EXPECT_NE(error("http://-h:80").find("host '-h'"), std::string::npos);
  EXPECT_NE(error(std::string("http://h:80\0", 12)).find("port '80\\x00'"), std::string::npos);
  // well formed: names, IPv4 and IPv6 addresses, one trailing '/'
  for (const char* url :
       {"http://127.0.0.1:8080", "http://localhost:1", "http://cell-7.plant:65535",
        "http://[::1]:8080", "http://[fe80::1]:80/", "http://127.0.0.1:8080/"}) {
    EXPECT_EQ(error(url), "") << url;
  }
}

}  // namespace
}  // namespace hrc
