#include "hrc/eval/eval.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hrc/learner/registry.h"
#include "test_util.h"

namespace hrc {
namespace {

TEST(EvalTest, SummaryMatchesHandComputation) {
  Summary s = Summarize(std::vector<double>{1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.std, 1.2909944487, 1e-9);
  EXPECT_NEAR(s.ci95, 3.182 * 1.2909944487 / 2, 1e-9);
  Summary one = Summarize(std::vector<double>{5});
  EXPECT_EQ(one.mean, 5);
  EXPECT_EQ(one.ci95, 0);
}

TEST(EvalTest, ParetoFrontKeepsTheUndominatedPointsOfTheBestSuccessRate) {
  // (cycle time, halts, success); the front by hand
  using P = OperatingPoint;
  EXPECT_TRUE(ParetoFront({}).empty());
  EXPECT_EQ(ParetoFront({P{30, 2, 1}}), std::vector<bool>{true});  // a single point
  // a trade-off: neither dominates the other
  EXPECT_EQ(ParetoFront({P{25, 9, 1}, P{30, 1, 1}}), (std::vector<bool>{true, true}));
  // all dominated but one: the fastest with the fewest halts
  EXPECT_EQ(ParetoFront({P{30, 5, 1}, P{24, 1, 1}, P{26, 3, 1}, P{24, 2, 1}}),
            (std::vector<bool>{false, true, false, false}));
  // ties: equal in one coordinate and worse in the other is dominated; equal in both is not
  EXPECT_EQ(ParetoFront({P{25, 3, 1}, P{25, 4, 1}, P{26, 3, 1}}),
            (std::vector<bool>{true, false, false}));
  EXPECT_EQ(ParetoFront({P{25, 3, 1}, P{25, 3, 1}, P{27, 1, 1}}),
            (std::vector<bool>{true, true, true}));  // duplicates are both on the front
  // only the best success rate competes (within 1e-12): a point that finishes fewer orders is
  // off the front however good, and does not push the others off
  EXPECT_EQ(ParetoFront({P{30, 5, 1}, P{20, 0, 0.9}, P{31, 6, 1 - 1e-13}}),
            (std::vector<bool>{true, false, false}));
  // no point finishes an order: all compete at success 0
  EXPECT_EQ(ParetoFront({P{60, 2, 0}, P{60, 1, 0}}), (std::vector<bool>{false, true}));
}

TEST(EvalTest, ResultsIdenticalAcrossThreadCounts) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=8"});
  auto make = ResolvePolicy("greedy", hrc_test::MakeConfig());
  EvalResult one = Evaluate(c, "greedy", make, 4, 11, 1);
  EvalResult two = Evaluate(c, "greedy", make, 4, 11, 2);
  EvalResult four = Evaluate(c, "greedy", make, 4, 11, 4);
  ASSERT_EQ(one.episodes.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    for (const EvalResult* r : {&two, &four}) {
      EXPECT_EQ(one.episodes[i].sim_s, r->episodes[i].sim_s);
      EXPECT_EQ(one.episodes[i].halts, r->episodes[i].halts);
      EXPECT_EQ(one.episodes[i].episode_return, r->episodes[i].episode_return);
      EXPECT_EQ(one.episodes[i].min_separation_m, r->episodes[i].min_separation_m);
    }
  }
  EXPECT_EQ(ToCsv(one), ToCsv(four));
}

// greedy on the thread that called Evaluate, failing on any other thread; the caller's policy
// holds its first decision until a worker has failed, so a worker thread gets an episode
class FailOnWorkerPolicy : public Policy {
 public:
  struct Shared {
    std::thread::id caller = std::this_thread::get_id();
    std::atomic<bool> failed{false};
  };
  explicit FailOnWorkerPolicy(Shared* shared) : shared_(shared) {}
  int Act(const Env& env, const Observation& obs, const ActionMask& mask) override {
    if (std::this_thread::get_id() != shared_->caller) {
      shared_->failed.store(true);
      throw std::runtime_error("policy failed on a worker thread");
    }
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!shared_->failed.load() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::yield();
    }
    return greedy_.Act(env, obs, mask);
  }

 private:
  Shared* shared_;
  GreedyPolicy greedy_;
};

TEST(EvalTest, PolicyExceptionOnAWorkerThreadReachesTheCaller) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=3"});
  FailOnWorkerPolicy::Shared shared;
  auto make = [&] { return std::make_unique<FailOnWorkerPolicy>(&shared); };
  try {
    Evaluate(c, "fail-on-worker", make, 4, 20, 2);
    ADD_FAILURE() << "no exception reached the caller";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "policy failed on a worker thread");
  }
  EXPECT_TRUE(shared.failed.load());
}

TEST(EvalTest, JsonHasTheDocumentedKeys) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=3"});
  EvalResult r = Evaluate(c, "random", ResolvePolicy("random", hrc_test::MakeConfig()), 2, 0, 2);
  std::string json = ToJson(r);
  const std::string obs_dim = "\"obs_dim\": " + std::to_string(ObsDim(PerceptionMode::kOracle));
  const std::string n_actions = "\"n_actions\": " + std::to_string(kNumActions);
  for (const std::string& key :
       {std::string("\"policy\": \"random\""), std::string("\"episodes\": 2"), obs_dim, n_actions,
        std::string("\"physics\": \"kinematic\""), std::string("\"cycle_time_min\""),
        std::string("\"halts\""), std::string("\"halted_s\""), std::string("\"slowed_s\""),
        std::string("\"min_separation_m\""), std::string("\"waits\""),
        std::string("\"tool_changes\""), std::string("\"success_rate\""),
        std::string("\"ci95\"")}) {
    EXPECT_NE(json.find(key), std::string::npos) << key;
  }
  std::string table = MarkdownTable({r});
  EXPECT_NE(table.find("| random | kinematic | 2 |"), std::string::npos) << table;
}

TEST(EvalTest, FilterCalibrationSumsTheEpisodesAndIsReported) {
  Config c = hrc_test::MakeConfig({"env.time_limit_min=4", "perception.mode=tracked"});
  EvalResult r = Evaluate(c, "greedy", ResolvePolicy("greedy", c), 2, 7, 2);
  long arrival = 0, departure = 0, zone = 0;
  ASSERT_EQ(r.calibrations.size(), 2u);
  for (const FilterCalibration& e : r.calibrations) {
    for (int b = 0; b < kTimeBins; ++b) {
      arrival += e.arrival[b].count;
      departure += e.departure[b].count;
    }
    for (const ProbabilityBin& x : e.zone) zone += x.count;
  }
  long r_arrival = 0, r_departure = 0, r_zone = 0;
  for (int b = 0; b < kTimeBins; ++b) {
    r_arrival += r.calibration.arrival[b].count;
    r_departure += r.calibration.departure[b].count;
  }
  for (const ProbabilityBin& x : r.calibration.zone) r_zone += x.count;
  ASSERT_GT(arrival, 0);
  ASSERT_GT(departure, 0);
  EXPECT_EQ(r_arrival, arrival);
  EXPECT_EQ(r_departure, departure);
  EXPECT_EQ(r_zone, zone);
  // every walking tick states a probability for each zone
  EXPECT_EQ(zone % kNumHumanZones, 0);
  const std::string md = CalibrationMarkdown(r);
  for (const char* head :
       {"| stated probability of a zone (walking) |", "| predicted seconds to arrival (walking) |",
        "| predicted seconds to leaving (working) |", "| 45.0+ s |"}) {
    EXPECT_NE(md.find(head), std::string::npos) << head << "\n" << md;
  }
  const std::string json = ToJson(r);
  for (const char* key : {"\"calibration\"", "\"zone_reliability\"", "\"mean_observed_s\""}) {
    EXPECT_NE(json.find(key), std::string::npos) << key;
  }
}

}  // namespace
}  // namespace hrc
