#include "hrc/serve/track_session.h"

#include <gtest/gtest.h>

#include <string>

#include "hrc/env/env.h"
#include "hrc/env/episode.h"
#include "hrc/env/policy.h"
#include "hrc/serve/cell_state.h"
#include "test_util.h"

namespace hrc {
namespace {

class TrackSessionTest : public hrc_test::MujocoTest {
 protected:
  Config config = hrc_test::MakeConfig({"perception.mode=tracked"});
  // the cell's process under the config's numbers
  Process process{hrc_test::Cell()->cell_ptr(), config.process, config.human};
  TrackSessions Sessions(int max = 4, double ttl = 60) {
    return TrackSessions(config, hrc_test::Cell(), max, ttl);
  }
  // a request through JSON text, as the server receives it
  TrackRequest Parse(const nlohmann::json& body) {
    return TrackRequestFromJson(nlohmann::json::parse(body.dump()), process);
  }
  // the body that starts `name` at the origin at time t with a fresh line
  nlohmann::json StartBody(const std::string& name, double t = 0) {
    return {
        {"session", name},
        {"start",
         {{"t", t}, {"position", {0.0, 1.0}}, {"line", LineToJson(process.Initial(), process)}}}};
  }
  // expects `body` to be refused with `status` and a message holding `words`
  void ExpectRefused(TrackSessions* s, const nlohmann::json& body, int status,
                     const std::string& words, double now = 0) {
    try {
      s->Track(Parse(body), now);
      ADD_FAILURE() << "accepted: " << body.dump();
    } catch (const RequestError& e) {
      EXPECT_EQ(e.status(), status) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  }
};

TEST_F(TrackSessionTest, ASessionFedTheTwinsTicksObservesAsTheTwin) {
  Env env(hrc_test::Cell(), hrc_test::DefaultPlanner(), config);
  TrackSessions sessions = Sessions();
  ProactiveRulePolicy policy;
  ProcessState sent;
  int d = 0;  // the decision
  // each of the first 60 decisions checked before it is taken (to the first failure)
  auto check = [&](const Observation& obs, const ActionMask& mask) {
    // stream the ticks since the last decision (the start at the first)
    nlohmann::json body = {{"session", "cell"}};
    if (d == 0) {
      body["start"] = TrackStartToJson(env);
      sent = env.twin().state();
    }
    const PerceptionLog& log = env.perception_log();
    body["ticks"] = TrackTicksToJson(log, 0, static_cast<int>(log.ticks.size()), process, &sent);
    sessions.Track(Parse(body), 0);
    // the decision's cell state by name, and what the session perceives
    const nlohmann::json act = nlohmann::json::parse(ActRequest(env, mask).dump());
    std::vector<double> raw = RawFromCellState(env.cell(), PerceptionMode::kTracked, act["state"]);
    const ProcessState line = LineFromRaw(PerceptionMode::kTracked, raw.data(), process, "state");
    const PerceivedHuman p = sessions.Perceive("cell", line, 0);
    ASSERT_EQ(ObservationFromRaw(process, PerceptionMode::kTracked, raw, &p), obs)
        << "decision " << d;
  };
  auto act = [&](const Env& e, const Observation& obs, const ActionMask& mask) {
    check(obs, mask);
    ++d;
    return policy.Act(e, obs, mask);
  };
  RunEpisode(&env, act, 21,
             [](const EpisodeStep& step) { return !HasFatalFailure() && step.index + 1 < 60; });
  if (HasFatalFailure()) return;
  EXPECT_GT(env.perception().tracker.measurements, 100);
}

TEST_F(TrackSessionTest, BadTicksAreRefusedAndLeaveTheSessionAsItWas) {
  TrackSessions s = Sessions();
  s.Track(Parse(StartBody("a")), 0);
  nlohmann::json good = {
      {"session", "a"},
      {"ticks", {{{"t", 0.1}, {"arrived", {{{"t", 0.05}, {"position", {0.05, 1.0}}}}}}}}};
  const nlohmann::json once = s.Track(Parse(good), 0);
  // a request whose last tick goes back in time: none of its ticks is applied
  nlohmann::json back = {{"session", "a"}, {"ticks", {{{"t", 0.2}}, {{"t", 0.15}}}}};
  ExpectRefused(&s, back, 422, "ticks[1].t' = 0.15: not after the session's time 0.2");
  EXPECT_EQ(s.Track(Parse({{"session", "a"}}), 0)["t"], once["t"]);
  ExpectRefused(&s,
                {{"session", "a"},
                 {"ticks", {{{"t", 0.3}, {"arrived", {{{"t", 0.4}, {"position", {0, 0}}}}}}}}},
                422, "after its tick's time");
  ExpectRefused(&s,
                {{"session", "a"},
                 {"ticks", {{{"t", 0.3}, {"arrived", {{{"t", -1.0}, {"position", {0, 0}}}}}}}}},
                422, "not after the latest measurement");
  ExpectRefused(&s, {{"session", "b"}, {"ticks", nlohmann::json::array()}}, 404,
                "session 'b': unknown or expired");
  ExpectRefused(&s, {{"session", "a"}, {"ticks", {{{"t", "soon"}}}}}, 422,
                "field 'ticks[0].t': expected a number");
  ExpectRefused(&s, {{"session", "a"}, {"ticks", {{{"t", 1}, {"colour", 1}}}}}, 422,
                "field 'ticks[0].colour': unknown");
  ExpectRefused(
      &s,
      {{"session", "a"}, {"ticks", {{{"t", 1}, {"arrived", {{{"t", 0.5}, {"position", {0}}}}}}}}},
      422, "field 'ticks[0].arrived[0].position': expected [x, y]");
  ExpectRefused(&s, {{"session", std::string(65, 'x')}}, 422, "field 'session': expected a name");
  ExpectRefused(&s, {{"ticks", nlohmann::json::array()}}, 422, "field 'session': missing");
  nlohmann::json no_line = StartBody("c");
  no_line["start"].erase("line");
  ExpectRefused(&s, no_line, 422, "field 'start.line': missing");
  // a start whose ticks are refused leaves no session behind
  nlohmann::json bad_start = StartBody("d", 5);
  bad_start["ticks"] = {{{"t", 4.0}}};
  ExpectRefused(&s, bad_start, 422, "not after the session's time 5");
  EXPECT_EQ(s.size(0), 1);
  // values the filter's arithmetic would overflow on
  ExpectRefused(&s,
                {{"session", "a"},
                 {"ticks", {{{"t", 1}, {"arrived", {{{"t", 0.5}, {"position", {1e308, 0}}}}}}}}},
                422, "field 'ticks[0].arrived[0].position[0]' = 1e+308: outside [-1000, 1000]");
  ExpectRefused(&s, {{"session", "a"}, {"ticks", {{{"t", 1e300}}}}}, 422,
                "field 'ticks[0].t' = 1e+300: outside [-1000000000, 1000000000]");
  TrackSessions near_zero = Sessions();
  near_zero.Track(Parse(StartBody("z", 0)), 0);
  ExpectRefused(
      &near_zero,
      {{"session", "z"},
       {"ticks", {{{"t", 1e-307}, {"arrived", {{{"t", 1e-307}, {"position", {999.0, 0}}}}}}}}},
      422, "in 1e-307 s: faster than a human (perception.max_speed 5 m/s");
  // the session still takes good ticks
  good["ticks"][0]["t"] = 0.5;
  good["ticks"][0]["arrived"][0]["t"] = 0.4;
  EXPECT_EQ(s.Track(Parse(good), 0)["t"].get<double>(), 0.5);
}

TEST_F(TrackSessionTest, SessionsAreBoundedExpireAndEnd) {
  TrackSessions s = Sessions(2, 10);
  s.Track(Parse(StartBody("a")), 0);
  s.Track(Parse(StartBody("b")), 1);
  EXPECT_EQ(s.size(1), 2);
  ExpectRefused(&s, StartBody("c"), 429, "2 sessions are live", 2);
  // 'a' expires: its name is unknown, and 'c' takes its place
  ExpectRefused(&s, {{"session", "a"}}, 404, "unknown or expired", 10.5);
  s.Track(Parse(StartBody("c")), 10.5);
  EXPECT_EQ(s.size(10.5), 2);
  // ending 'b' frees a place
  nlohmann::json end = {{"session", "b"}, {"end", true}};
  s.Track(Parse(end), 10.6);
  EXPECT_EQ(s.size(10.6), 1);
  ExpectRefused(&s, {{"session", "b"}}, 404, "unknown or expired", 10.7);
  EXPECT_THROW(s.Perceive("b", process.Initial(), 10.7), RequestError);
  // a restart forgets what the session had
  s.Track(Parse({{"session", "c"}, {"ticks", {{{"t", 3.0}}}}}), 11);
  EXPECT_EQ(s.Track(Parse(StartBody("c", 1.0)), 11)["t"].get<double>(), 1.0);
}

}  // namespace
}  // namespace hrc
