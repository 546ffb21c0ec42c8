#include "hrc/remote_policy.h"

#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "hrc/eval.h"
#include "hrc/ppo.h"
#include "hrc/server.h"
#include "test_util.h"

namespace hrc {
namespace {

const std::string kPolicy = std::string(HRC_SOURCE_DIR) + "/docs/runs/proactive";

class RemotePolicyTest : public hrc_test::MujocoTest {};

TEST_F(RemotePolicyTest, RemoteEvaluationEqualsLocalEvaluation) {
  const Config config = hrc_test::MakeConfig({"env.time_limit_min=20"});
  ServerOptions o;
  o.policy = kPolicy;
  o.port = 0;
  PolicyServer server(config, o);
  std::thread listener([&] { server.Listen(); });
  const int port = server.WaitUntilListening();
  ASSERT_GT(port, 0);
  const std::string url = "http://127.0.0.1:" + std::to_string(port);
  EvalResult local = Evaluate(config, "local", TrainedPolicyFactory(kPolicy), 3, 1000000, 2);
  EvalResult remote = Evaluate(config, "remote", RemotePolicyFactory(url), 3, 1000000, 2);
  server.Stop();
  listener.join();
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

}  // namespace
}  // namespace hrc
