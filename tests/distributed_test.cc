#include "hrc/learner/distributed.h"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app_runner.h"
#include "hrc/env/observation.h"
#include "hrc/env/vec_env.h"
#include "hrc/learner/ppo.h"
#include "hrc/learner/registry.h"
#include "palletizing.h"
#include "test_util.h"

extern char** environ;

namespace hrc {
namespace {

using hrc_test::RunApp;
using hrc_test::Slurp;
using hrc_test::WithoutWallTimes;

const int kOracleDim = ObsDim(PerceptionMode::kOracle);

// a TCP port on 127.0.0.1 that was free a moment ago
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
  socklen_t len = sizeof(addr);
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  close(fd);
  return ntohs(addr.sin_port);
}

ProcessGroupInfo Loopback(int rank, int world, int port) {
  ProcessGroupInfo info;
  info.present = true;
  info.rank = rank;
  info.world_size = world;
  info.master_addr = "127.0.0.1";
  info.master_port = port;
  return info;
}

// runs `body(rank, group)` on `world` ranks, one thread each, joined over loopback
template <typename F>
void OnRanks(int world, F body) {
  const int port = FreePort();
  std::vector<std::thread> threads;
  std::vector<std::string> errors(world);
  for (int r = 0; r < world; ++r) {
    threads.emplace_back([&, r] {
      try {
        std::unique_ptr<Collective> group = JoinProcessGroup(Loopback(r, world, port), 30);
        body(r, group.get());
      } catch (const std::exception& e) {
        errors[r] = e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int r = 0; r < world; ++r) EXPECT_EQ(errors[r], "") << "rank " << r;
}

// sets (or, with null, clears) the environment variables of a process group
void SetVariables(std::vector<std::pair<const char*, const char*>> vars) {
  for (auto [name, value] : vars) {
    if (value) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
}

class DistributedEnvironmentTest : public ::testing::Test {
 protected:
  void TearDown() override {
    SetVariables({{"WORLD_SIZE", nullptr},
                  {"RANK", nullptr},
                  {"LOCAL_RANK", nullptr},
                  {"LOCAL_WORLD_SIZE", nullptr},
                  {"MASTER_ADDR", nullptr},
                  {"MASTER_PORT", nullptr},
                  {"TORCHELASTIC_USE_AGENT_STORE", nullptr}});
  }
};

TEST_F(DistributedEnvironmentTest, ReadsTorchrunsVariablesAndNamesBadOnes) {
  EXPECT_FALSE(ProcessGroupFromEnvironment().present);
  SetVariables({{"WORLD_SIZE", "4"},
                {"RANK", "3"},
                {"LOCAL_RANK", "1"},
                {"LOCAL_WORLD_SIZE", "2"},
                {"MASTER_ADDR", "10.0.0.7"},
                {"MASTER_PORT", "29400"},
                {"TORCHELASTIC_USE_AGENT_STORE", "True"}});
  ProcessGroupInfo info = ProcessGroupFromEnvironment();
  EXPECT_TRUE(info.present);
  EXPECT_EQ(info.rank, 3);
  EXPECT_EQ(info.world_size, 4);
  EXPECT_EQ(info.local_rank, 1);
  EXPECT_EQ(info.local_world_size, 2);
  EXPECT_EQ(info.master_addr, "10.0.0.7");
  EXPECT_EQ(info.master_port, 29400);
  EXPECT_TRUE(info.agent_store);
  auto expect_refused = [](const char* name, const char* value, const std::string& words) {
    const char* old = std::getenv(name);
    const std::string keep = old ? old : "";
    setenv(name, value, 1);
    try {
      ProcessGroupFromEnvironment();
      ADD_FAILURE() << name << "=" << value << " accepted";
    } catch (const DistributedError& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
    if (old) setenv(name, keep.c_str(), 1);
  };
  expect_refused("RANK", "4", "RANK='4': expected an integer in [0, 3]");
  expect_refused("WORLD_SIZE", "two", "WORLD_SIZE='two'");
  expect_refused("MASTER_PORT", "70000", "MASTER_PORT='70000': expected an integer in [1, 65535]");
  unsetenv("MASTER_ADDR");
  try {
    ProcessGroupFromEnvironment();
    ADD_FAILURE() << "no MASTER_ADDR accepted";
  } catch (const DistributedError& e) {
    EXPECT_NE(std::string(e.what()).find("MASTER_ADDR is not set"), std::string::npos);
  }
  SetVariables({{"WORLD_SIZE", nullptr}});
  try {
    ProcessGroupFromEnvironment();
    ADD_FAILURE() << "RANK without WORLD_SIZE accepted";
  } catch (const DistributedError& e) {
    EXPECT_NE(std::string(e.what()).find("WORLD_SIZE is not"), std::string::npos);
  }
}

TEST(DistributedTest, CollectivesSumGatherAndBroadcast) {
  OnRanks(3, [](int rank, Collective* group) {
    std::vector<float> f = {float(rank), 1.5f};
    group->AllReduceSum(f.data(), f.size());
    EXPECT_EQ(f, (std::vector<float>{3.f, 4.5f}));
    double d[1] = {0.25 * (rank + 1)};
    group->AllReduceSum(d, 1);
    EXPECT_EQ(d[0], 1.5);
    std::vector<std::string> all = group->Gather("from " + std::to_string(rank));
    if (rank == 0) {
      EXPECT_EQ(all, (std::vector<std::string>{"from 0", "from 1", "from 2"}));
    } else {
      EXPECT_TRUE(all.empty());
    }
    EXPECT_EQ(group->Broadcast(rank == 0 ? std::string("a\0b", 3) : "ignored"),
              std::string("a\0b", 3));
    // a refusal on rank 0 ends every rank
    try {
      FromRankZero(*group, []() -> std::string { throw std::runtime_error("bad folder"); });
      ADD_FAILURE() << "rank " << rank << " went on";
    } catch (const DistributedError& e) {
      EXPECT_NE(rank, 0);
      EXPECT_NE(std::string(e.what()).find("rank 0 stopped the run: bad folder"),
                std::string::npos);
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(rank, 0);
    }
    EXPECT_GT(group->comm_s(), 0);
  });
}

TEST(DistributedTest, RendezvousThatNeverCompletesEndsWithinTheTimeout) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    JoinProcessGroup(Loopback(0, 2, FreePort()), 2);  // rank 1 never comes
    ADD_FAILURE() << "joined alone";
  } catch (const DistributedError& e) {
    EXPECT_NE(std::string(e.what()).find("rank 0 of 2: the rendezvous at 127.0.0.1:"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("did not complete within 2 s"), std::string::npos);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
}

// one PPO update over the whole rollout (one minibatch), for comparing ranks with one process
Config FullBatch(int total_envs) {
  return hrc_test::MakeConfig({"env.time_limit_min=4", "learner.n_steps=32",
                               "learner.batch_size=" + std::to_string(32 * total_envs),
                               "learner.n_epochs=1", "learner.hidden=16"});
}

TEST(DistributedTest, TwoRankUpdateEqualsOneProcessOverTheUnionOfTheirData) {
  const Config c = FullBatch(4);
  VecEnv env(c, 4, 1, 31);
  PpoTrainer one(c.learner, kOracleDim, kNumActions, 31);
  env.Reset();
  UpdateMetrics single = one.Iterate(&env);
  const std::vector<float> expected = one.Parameters();
  std::vector<float> params[2];
  UpdateMetrics metrics[2];
  OnRanks(2, [&](int rank, Collective* group) {
    VecEnv slice(c, 2, 1, 31, 2 * rank, 4);  // envs [2r, 2r + 2) of the 4
    PpoTrainer trainer(c.learner, kOracleDim, kNumActions, 31, "oracle", group, 2 * rank);
    slice.Reset();
    metrics[rank] = trainer.Iterate(&slice);
    params[rank] = trainer.Parameters();
  });
  ASSERT_EQ(params[0].size(), expected.size());
  EXPECT_EQ(params[0], params[1]);  // every rank holds the same parameters, bit for bit
  double worst = 0;
  for (size_t i = 0; i < expected.size(); ++i) {
    worst = std::max(worst, double(std::abs(params[0][i] - expected[i])));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(metrics[0].timesteps, single.timesteps);  // global step counts
  EXPECT_NEAR(metrics[0].policy_loss, single.policy_loss, 1e-5);
  EXPECT_NEAR(metrics[0].value_loss, single.value_loss, 1e-4 * std::abs(single.value_loss));
  EXPECT_NEAR(metrics[0].explained_variance, single.explained_variance, 1e-5);
}

TEST(DistributedTest, TwoRankImitationEqualsOneProcessOverTheUnion) {
  Config c = FullBatch(4);
  c.learner.imitation_steps = 32;
  c.learner.imitation_epochs = 1;  // one minibatch of all 4 x 32 labelled rows
  auto greedy = ResolvePolicy("greedy", hrc_test::MakeConfig());
  VecEnv env(c, 4, 1, 17);
  env.SetTeacher(greedy);
  PpoTrainer one(c.learner, kOracleDim, kNumActions, 17);
  env.Reset();
  const ImitationMetrics single = one.Imitate(&env);
  const std::vector<float> expected = one.Parameters();
  std::vector<float> params[2];
  ImitationMetrics metrics[2];
  OnRanks(2, [&](int rank, Collective* group) {
    VecEnv slice(c, 2, 1, 17, 2 * rank, 4);
    slice.SetTeacher(greedy);
    PpoTrainer trainer(c.learner, kOracleDim, kNumActions, 17, "oracle", group, 2 * rank);
    slice.Reset();
    metrics[rank] = trainer.Imitate(&slice);
    params[rank] = trainer.Parameters();
  });
  EXPECT_EQ(params[0], params[1]);
  double worst = 0;
  for (size_t i = 0; i < expected.size(); ++i) {
    worst = std::max(worst, double(std::abs(params[0][i] - expected[i])));
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(metrics[0].samples, single.samples);
  EXPECT_DOUBLE_EQ(metrics[0].agreement, single.agreement);
  EXPECT_NEAR(metrics[0].policy_loss, single.policy_loss, 1e-5);
}

TEST(DistributedTest, CheckpointHoldsEveryRanksEnvironmentsAndResumesTheSlices) {
  const Config c = FullBatch(4);
  const std::string path = testing::TempDir() + "/distributed_resume.pt";
  std::vector<float> uninterrupted[2], resumed[2];
  OnRanks(2, [&](int rank, Collective* group) {
    VecEnv a(c, 2, 1, 5, 2 * rank, 4);
    PpoTrainer ta(c.learner, kOracleDim, kNumActions, 5, "oracle", group, 2 * rank);
    a.Reset();
    ta.Iterate(&a);
    ta.Save(path, &a);  // rank 0 writes
    ta.Iterate(&a);
    uninterrupted[rank] = ta.Parameters();
    VecEnv b(c, 2, 1, 5, 2 * rank, 4);
    PpoTrainer tb(c.learner, kOracleDim, kNumActions, 5, "oracle", group, 2 * rank);
    tb.Load(path, &b);
    tb.Iterate(&b);
    resumed[rank] = tb.Parameters();
  });
  EXPECT_EQ(resumed[0], uninterrupted[0]);
  EXPECT_EQ(resumed[1], uninterrupted[1]);
  // one process of 4 environments resumes the 2 x 2 checkpoint as its own
  VecEnv whole(c, 4, 1, 5);
  PpoTrainer t(c.learner, kOracleDim, kNumActions, 5);
  t.Load(path, &whole);
  t.Iterate(&whole);
  double worst = 0;
  const std::vector<float> p = t.Parameters();
  for (size_t i = 0; i < p.size(); ++i) {
    worst = std::max(worst, double(std::abs(p[i] - uninterrupted[0][i])));
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(DistributedTest, BatchSizeMustSplitEvenly) {
  OnRanks(2, [](int rank, Collective* group) {
    LearnerConfig lc;
    lc.batch_size = 63;
    try {
      PpoTrainer t(lc, kOracleDim, kNumActions, 1, "oracle", group, rank);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("learner.batch_size 63 is not a multiple of the "
                                           "world size 2"),
                std::string::npos);
    }
  });
}

// --- hrc_train as ranks ------------------------------------------------------------------

const char* kTiny =
    " --steps 2048 --envs 2 --quiet --no-eval --threads 1 --set learner.n_steps=128"
    " --set learner.hidden=16 --set env.time_limit_min=3 --set learner.imitation_rounds=0"
    " --set distributed.timeout_s=20";

std::string Fresh(const std::string& name) {
  const std::string dir = testing::TempDir() + "/distributed_" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

// the shell prefix that makes a command rank `rank` of `world` on loopback port `port`
std::string Rank(int rank, int world, int port) {
  return "WORLD_SIZE=" + std::to_string(world) + " RANK=" + std::to_string(rank) +
         " LOCAL_RANK=" + std::to_string(rank) + " LOCAL_WORLD_SIZE=" + std::to_string(world) +
         " MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(port) + " ";
}

// runs hrc_train as `world` ranks in the background; returns every rank's exit status and
// output
std::vector<hrc_test::Outcome> RunRanks(int world, const std::string& args) {
  const int port = FreePort();
  std::vector<std::thread> threads;
  std::vector<hrc_test::Outcome> out(world);
  for (int r = 0; r < world; ++r) {
    threads.emplace_back([&, r] {
      out[r] = hrc_test::RunCommand(Rank(r, world, port) + "timeout 120 " +
                                    std::string(HRC_BINARY_DIR) + "/hrc_train " + args);
    });
  }
  for (std::thread& t : threads) t.join();
  return out;
}

TEST(DistributedTrainTest, WorldSizeOneIsBitIdenticalToAPlainRun) {
  const std::string plain = Fresh("plain"), one = Fresh("one");
  ASSERT_EQ(RunApp("hrc_train --out " + plain + kTiny).status, 0);
  hrc_test::Outcome o = hrc_test::RunCommand(Rank(0, 1, FreePort()) + HRC_BINARY_DIR +
                                             "/hrc_train --out " + one + kTiny);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_EQ(WithoutWallTimes(Slurp(one + "/metrics.csv")),
            WithoutWallTimes(Slurp(plain + "/metrics.csv")));
  hrc::PpoTrainer a(hrc_test::MakeConfig({"learner.hidden=16"}).learner, kOracleDim, kNumActions,
                    0);
  hrc::PpoTrainer b(hrc_test::MakeConfig({"learner.hidden=16"}).learner, kOracleDim, kNumActions,
                    0);
  a.Load(plain + "/checkpoint.pt", nullptr);
  b.Load(one + "/checkpoint.pt", nullptr);
  EXPECT_EQ(a.Parameters(), b.Parameters());
}

TEST(DistributedTrainTest, TwoRanksRerunGiveTheSameMetricsAndResumeOnlyOnTwo) {
  const std::string a = Fresh("two_a"), b = Fresh("two_b");
  for (const std::string& dir : {a, b}) {
    for (const hrc_test::Outcome& o : RunRanks(2, "--out " + dir + kTiny)) {
      ASSERT_EQ(o.status, 0) << o.output;
    }
  }
  const std::string metrics = Slurp(a + "/metrics.csv");
  EXPECT_EQ(std::count(metrics.begin(), metrics.end(), '\n'), 1 + 2048 / (128 * 2 * 2));
  EXPECT_EQ(WithoutWallTimes(metrics), WithoutWallTimes(Slurp(b + "/metrics.csv")));
  EXPECT_NE(Slurp(a + "/run.yaml").find("ranks: 2"), std::string::npos);
  // another world size is refused, naming both
  hrc_test::Outcome one = RunApp("hrc_train --resume " + a + " --steps 4096 --quiet --no-eval");
  EXPECT_NE(one.status, 0);
  EXPECT_NE(one.output.find("trained on 2 rank(s) of 2 environments and resumes only on 2 "
                            "(this launch has 1)"),
            std::string::npos)
      << one.output;
  // the same world size continues
  for (const hrc_test::Outcome& o :
       RunRanks(2, "--resume " + a + " --steps 3072 --quiet --no-eval --threads 1")) {
    EXPECT_EQ(o.status, 0) << o.output;
  }
  const std::string more = Slurp(a + "/metrics.csv");
  EXPECT_EQ(std::count(more.begin(), more.end(), '\n'), 1 + 3072 / (128 * 2 * 2));
}

// starts a command in the background through the shell; returns its pid
pid_t Spawn(const std::string& command) {
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  return pid;
}

TEST(DistributedTrainTest, AKilledRankEndsTheOtherWithinTheTimeout) {
  const std::string dir = Fresh("killed");
  const int port = FreePort();
  const std::string binary = std::string(HRC_BINARY_DIR) + "/hrc_train";
  const std::string args = " --out " + dir +
                           " --steps 1000000 --envs 2 --quiet --no-eval --threads 1"
                           " --set learner.n_steps=128 --set learner.hidden=16"
                           " --set env.time_limit_min=3 --set learner.imitation_rounds=0"
                           " --set distributed.timeout_s=10 --set learner.checkpoint_every=1";
  // rank 1 replaces its shell (exec) so that its pid is the trainer's
  pid_t victim = Spawn(Rank(1, 2, port) + "exec " + binary + args + " > /dev/null 2>&1");
  ASSERT_GT(victim, 0);
  std::thread survivor_thread;
  hrc_test::Outcome survivor;
  survivor_thread = std::thread(
      [&] { survivor = hrc_test::RunCommand(Rank(0, 2, port) + "timeout 240 " + binary + args); });
  // kill rank 1 once training is under way (metrics have rows)
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(150);
  auto rows = [&] {
    const std::string csv = Slurp(dir + "/metrics.csv");
    return std::count(csv.begin(), csv.end(), '\n') - 1;
  };
  while (rows() < 2 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const bool started = rows() >= 2;
  const auto killed_at = std::chrono::steady_clock::now();
  // kill and reap rank 1 and join rank 0 on every path, so that a failure cannot hang the test
  EXPECT_EQ(kill(victim, SIGKILL), 0);
  int status = 0;
  waitpid(victim, &status, 0);
  survivor_thread.join();
  ASSERT_TRUE(started) << "training did not start: " << survivor.output;
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  // the survivor gives up after the 10 s timeout, not at `timeout 240`
  EXPECT_LT(took, 10 + 60) << "the survivor outlived the timeout";
  EXPECT_NE(survivor.status, 0);
  EXPECT_NE(survivor.output.find("error: distributed: rank 0 of 2:"), std::string::npos)
      << survivor.output;
  EXPECT_NE(survivor.output.find("rank 1 stopped answering"), std::string::npos) << survivor.output;
  // the last checkpoint stays intact: it loads
  hrc::PpoTrainer t(hrc_test::MakeConfig({"learner.hidden=16"}).learner, kOracleDim, kNumActions,
                    0);
  EXPECT_NO_THROW(t.Load(dir + "/checkpoint.pt", nullptr));
}

}  // namespace
}  // namespace hrc
