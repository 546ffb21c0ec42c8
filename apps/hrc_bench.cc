// hrc_bench: speed of the twin and the environment, against MuJoCo's own stepping of the same
// MJCF in the same run.
#include <httplib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>
#include <tuple>

#include "app_common.h"
#include "hrc/base/clock.h"
#include "hrc/env/episode.h"
#include "hrc/env/vec_env.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/ppo.h"
#include "hrc/plan/rollout.h"
#include "hrc/render/episode_video.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/server.h"
#include "hrc/serve/track_session.h"
#include "slow_clients.h"

namespace {

// mj_step on the bare cell with small control noise, as mujoco-testspeed does
double TestspeedStepsPerSecond(const mjModel* m, int steps) {
  mjData* d = mj_makeData(m);
  if (m->nkey > 0) mj_resetDataKeyframe(m, d, 0);
  std::mt19937_64 rng(0);
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<double> base(d->ctrl, d->ctrl + m->nu);
  double t0 = hrc::MonotonicSeconds();
  for (int i = 0; i < steps; ++i) {
    for (int k = 0; k < m->nu; ++k) d->ctrl[k] = base[k] + noise(rng);
    mj_step(m, d);
  }
  double rate = steps / (hrc::MonotonicSeconds() - t0);
  mj_deleteData(d);
  return rate;
}

// runs /usr/bin/mujoco-testspeed on `path` if present; returns its steps/s or -1
double CliTestspeed(const std::string& path, int steps) {
  std::string cmd = "mujoco-testspeed '" + path + "' " + std::to_string(steps) + " 1 0.01 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char line[512];
  double rate = -1;
  while (std::fgets(line, sizeof(line), p)) {
    double v;
    if (std::sscanf(line, " Steps per second : %lf", &v) == 1) rate = v;
  }
  pclose(p);
  return rate;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct PairedPhysics {
  double reference = 0, twin = 0, ratio = 0;
};

// alternates chunks of `chunk` reference steps and `chunk` steps of the twin's dynamic mode (a
// greedy episode, with all twin logic), `rounds` times; medians of rates and paired ratios
PairedPhysics PairedPhysicsRate(const hrc::Config& dyn, std::shared_ptr<const hrc::CellModel> cell,
                                int rounds, int chunk, uint64_t seed) {
  auto planner = std::make_shared<const hrc::Planner>(cell, dyn.robot);
  hrc::Env env(cell, planner, dyn);
  hrc::GreedyPolicy greedy;
  // not RunEpisode: the loop runs chunks of physics steps across episodes (a new one where one
  // ends), timed between MuJoCo's reference chunks
  hrc::ResetResult rr = env.Reset(seed);
  hrc::Observation obs = rr.obs;
  hrc::ActionMask mask = rr.action_mask;
  std::vector<double> ref, twin, ratio;
  for (int k = 0; k < rounds; ++k) {
    double r = TestspeedStepsPerSecond(cell->model(), chunk);
    long start = env.twin().counters().physics_steps;
    double t0 = hrc::MonotonicSeconds();
    while (env.twin().counters().physics_steps - start < chunk) {
      if (env.done()) {
        rr = env.Reset(++seed);
        obs = rr.obs;
        mask = rr.action_mask;
        start = 0;
      }
      hrc::StepResult s = env.Step(greedy.Act(env, obs, mask));
      obs = s.obs;
      mask = s.action_mask;
    }
    double t = (env.twin().counters().physics_steps - start) / (hrc::MonotonicSeconds() - t0);
    ref.push_back(r);
    twin.push_back(t);
    ratio.push_back(t / r);
  }
  return {Median(ref), Median(twin), Median(ratio)};
}

struct LearnerNumbers {
  double collect_samples_per_s = 0, update_samples_per_s = 0, collect_share = 0, total_per_s = 0;
};

// a few PPO iterations with the config's learner settings: collection vs update
LearnerNumbers MeasureLearner(const hrc::Config& config, int envs, int threads, int updates) {
  hrc::VecEnv env(config, envs, threads, 77);
  hrc::PpoTrainer trainer(config.learner, env.obs_dim(), env.num_actions(), 77);
  env.Reset();
  double collect = 0, update = 0;
  long samples = 0;
  for (int u = 0; u < updates; ++u) {
    hrc::UpdateMetrics m = trainer.Iterate(&env);
    collect += m.collect_s;
    update += m.update_s;
    samples += long(config.learner.n_steps) * envs;
  }
  LearnerNumbers n;
  n.collect_samples_per_s = samples / collect;
  n.update_samples_per_s = samples / update;
  n.collect_share = collect / (collect + update);
  n.total_per_s = samples / (collect + update);
  return n;
}

nlohmann::ordered_json Json(const LearnerNumbers& n) {
  return {{"collect_samples_per_s", n.collect_samples_per_s},
          {"update_samples_per_s", n.update_samples_per_s},
          {"collect_share", n.collect_share},
          {"update_share", 1 - n.collect_share},
          {"samples_per_s", n.total_per_s}};
}

std::string CpuName() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

struct ModeNumbers {
  double decisions_per_s = 0, realtime_factor = 0, physics_steps_per_s = 0, sim_s = 0;
};

ModeNumbers Measure(const hrc::Config& config, int episodes, int threads, uint64_t seed) {
  hrc::EvalResult r = hrc::Evaluate(config, "greedy", hrc::ResolvePolicy("greedy", config),
                                    episodes, seed, threads);
  ModeNumbers n;
  double decisions = 0, steps = 0;
  for (const auto& e : r.episodes) {
    decisions += e.decisions;
    n.sim_s += e.sim_s;
    steps += e.physics_steps;
  }
  n.decisions_per_s = decisions / r.wall_s;
  n.realtime_factor = n.sim_s / r.wall_s;
  n.physics_steps_per_s = steps / r.wall_s;
  return n;
}

nlohmann::ordered_json Json(const ModeNumbers& n) {
  return {{"decisions_per_s", n.decisions_per_s},
          {"realtime_factor", n.realtime_factor},
          {"physics_steps_per_s", n.physics_steps_per_s}};
}

struct RenderNumbers {
  int frames = 0;
  double render_fps = 0, overall_fps = 0;
};

// renders `frames` frames of a greedy episode (a frame per simulated 0.1 s) into an MP4 in /tmp
// what copying an environment's state costs: EnvState snapshot + restore, and its memory
struct StateNumbers {
  double snapshot_restore_us = 0;
  double snapshot_us = 0;
  long state_bytes = 0;         // mjData main buffer + info header (the physics part)
  long env_bytes = 0;           // one environment: its mjData (buffer, stack reserve) and objects
  long shared_model_bytes = 0;  // the mjModel all environments share (per env before sharing)
};

// the rollout planner's decision latency at the config's planner.* setting
struct PlannerNumbers {
  int threads = 0, decisions = 0;
  double median_s = 0, p95_s = 0, max_s = 0;
};

// times `decisions` decisions of the planner searching `depth` decisions deep (1: `rollout`,
// planner.tree_depth: `tree`) over an episode that the greedy policy drives (so every decision
// is taken from the same states whatever the planner picks)
PlannerNumbers MeasurePlanner(hrc::Config config, int threads, int decisions, uint64_t seed,
                              int depth) {
  config.planner.threads = threads;
  auto cell = hrc::CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const hrc::Planner>(cell, config.robot);
  hrc::Env env(cell, planner, config);
  hrc::RolloutPolicy rollout(config.planner, hrc::ResolvePolicy("greedy", config),
                             hrc::RolloutFuture::kSampled, depth);
  hrc::GreedyPolicy greedy;
  rollout.Reset(seed);
  std::vector<double> t;
  hrc::RunEpisode(
      &env,
      [&](const hrc::Env& e, const hrc::Observation& obs, const hrc::ActionMask& mask) {
        auto start = std::chrono::steady_clock::now();
        rollout.Act(e, obs, mask);
        t.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        return greedy.Act(e, obs, mask);
      },
      seed, [&](const hrc::EpisodeStep& step) { return step.index + 1 < decisions; });
  std::sort(t.begin(), t.end());
  PlannerNumbers n;
  n.threads = threads;
  n.decisions = static_cast<int>(t.size());
  n.median_s = t[t.size() / 2];
  n.p95_s = t[std::min(t.size() - 1, t.size() * 95 / 100)];
  n.max_s = t.back();
  return n;
}

nlohmann::ordered_json Json(const PlannerNumbers& n) {
  return {{"threads", n.threads},
          {"decisions", n.decisions},
          {"median_s", n.median_s},
          {"p95_s", n.p95_s},
          {"max_s", n.max_s}};
}

StateNumbers MeasureState(const hrc::Config& config, uint64_t seed) {
  auto cell = hrc::CellModel::ForConfig(config.env);
  auto planner = std::make_shared<const hrc::Planner>(cell, config.robot);
  hrc::Env env(cell, planner, config);
  hrc::GreedyPolicy greedy;
  hrc::RunEpisode(&env, &greedy, seed,
                  [](const hrc::EpisodeStep& step) { return step.index + 1 < 30; });
  hrc::EnvState state;
  env.Snapshot(&state);
  const int n = 2000;
  double t0 = hrc::MonotonicSeconds();
  for (int i = 0; i < n; ++i) env.Snapshot(&state);
  double t1 = hrc::MonotonicSeconds();
  for (int i = 0; i < n; ++i) {
    env.Snapshot(&state);
    env.Restore(state);
  }
  double t2 = hrc::MonotonicSeconds();
  StateNumbers out;
  out.snapshot_us = (t1 - t0) / n * 1e6;
  out.snapshot_restore_us = (t2 - t1) / n * 1e6;
  const mjData* d = env.twin().data();
  out.state_bytes = static_cast<long>(state.twin.physics.ToBytes().size());
  out.env_bytes = static_cast<long>(sizeof(hrc::Env) + sizeof(mjData) + d->nbuffer +
                                    sizeof(mjtNum) * static_cast<long>(d->nstack));
  out.shared_model_bytes = cell->model()->nbuffer;
  return out;
}

RenderNumbers MeasureRender(const hrc::Config& config, int frames, uint64_t seed) {
  hrc::EpisodeVideoOptions o;
  o.render = config.render;
  o.render.fps = 30;
  o.render.speed = 3;
  o.render.max_seconds = frames * o.render.speed / o.render.fps;
  o.video_path = "/tmp/hrc_bench_render.mp4";
  auto policy = hrc::ResolvePolicy("greedy", config)();
  hrc::EpisodeVideoResult r = hrc::RenderEpisode(config, "greedy", policy.get(), seed, o);
  std::remove(o.video_path.c_str());
  return {r.frames, r.frames / r.render_s, r.frames / r.frames_wall_s};
}

// the service under load: `clients` threads, each with its own keep-alive connection, send
// `requests` decisions each (those of a greedy episode, in turn) to an in-process hrc_serve;
// round-trip latencies as the clients see them. A decision is one act request; in tracked mode
// each client is a cell session and a decision is its POST /v1/track of the ticks since the
// last one (the episode's start at its first) followed by the act request.
struct ServeNumbers {
  long requests = 0, errors = 0;
  double wall_s = 0, per_s = 0, p50_ms = 0, p99_ms = 0, max_ms = 0;
  double track_p50_ms = 0, track_p99_ms = 0, decision_p99_ms = 0;  // tracked mode
  double track_bytes = 0, track_ticks = 0;  // tracked mode: mean per track request
  long rss_before = 0, rss_after = 0;
  int slow_connected = 0;  // slow clients connected when the load started
  long slow_drops = 0;     // times the server dropped one (--read-timeout), each reconnecting
};

// the median and 99th percentile of `v` (sorted in place)
std::pair<double, double> Quantiles(std::vector<double>* v) {
  std::sort(v->begin(), v->end());
  if (v->empty()) return {0, 0};
  return {(*v)[v->size() / 2], (*v)[std::min(v->size() - 1, size_t(0.99 * v->size()))]};
}

ServeNumbers MeasureServe(const hrc::Config& config, const std::string& policy, int clients,
                          int requests, int slow, uint64_t seed) {
  const bool tracked = config.perception.mode == hrc::PerceptionMode::kTracked;
  // every decision of a greedy episode: its act body and (tracked) its track body, with the
  // session named by each client
  std::vector<nlohmann::json> acts, tracks;
  {
    auto cell = hrc::CellModel::ForConfig(config.env);
    hrc::Env env(cell, std::make_shared<const hrc::Planner>(cell, config.robot), config);
    hrc::GreedyPolicy greedy;
    hrc::ProcessState sent;  // the line as the session last heard it
    hrc::RunEpisode(
        &env,
        [&](const hrc::Env& e, const hrc::Observation& obs, const hrc::ActionMask& mask) {
          if (acts.empty()) sent = e.twin().state();  // the first decision: as reset
          acts.push_back(hrc::ActRequest(e, mask));
          if (tracked) {
            const hrc::PerceptionLog& log = e.perception_log();
            nlohmann::json track;
            if (tracks.empty()) track["start"] = hrc::TrackStartToJson(e);
            track["ticks"] = hrc::TrackTicksToJson(log, 0, static_cast<int>(log.ticks.size()),
                                                   e.twin().process(), &sent);
            tracks.push_back(std::move(track));
          }
          return greedy.Act(e, obs, mask);
        },
        seed);
  }
  std::vector<std::vector<std::string>> act_bodies(clients), track_bodies(clients);
  for (int c = 0; c < clients; ++c) {
    for (size_t i = 0; i < acts.size(); ++i) {
      if (tracked) {
        const std::string session = "load-" + std::to_string(c);
        acts[i]["session"] = tracks[i]["session"] = session;
        track_bodies[c].push_back(tracks[i].dump());
      }
      act_bodies[c].push_back(acts[i].dump());
    }
  }
  ServeNumbers n;
  for (size_t i = 0; i < tracks.size(); ++i) {
    n.track_bytes += double(track_bodies[0][i].size()) / tracks.size();
    n.track_ticks += double(tracks[i]["ticks"].size()) / tracks.size();
  }
  hrc::ServerOptions o;
  o.policy = policy;
  o.port = 0;
  o.threads = clients;
  o.max_body_bytes = size_t(4) << 20;  // a long step's ticks
  hrc::PolicyServer server(config, o);
  std::thread listener([&] { server.Listen(); });
  const int port = server.WaitUntilListening();
  // the broken clients dribble from before the first request to after the last
  hrc_app::SlowClients slow_clients(port, slow);
  if (slow > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (slow_clients.connected() < slow && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    n.slow_connected = slow_clients.connected();
  }
  n.rss_before = hrc::ResidentMemoryBytes();
  std::vector<std::vector<double>> latency(clients), track_latency(clients), decision(clients);
  std::vector<long> errors(clients, 0);
  // each client connects first, one after the other (Debian's cpp-httplib listens with a
  // backlog of 5: simultaneous connects beyond it wait for a SYN retransmit, ~1 s)
  std::vector<std::unique_ptr<httplib::Client>> connections;
  for (int c = 0; c < clients; ++c) {
    connections.push_back(std::make_unique<httplib::Client>("127.0.0.1", port));
    connections.back()->set_keep_alive(true);
    connections.back()->set_tcp_nodelay(true);
    connections.back()->Get("/v1/health");
  }
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      httplib::Client& client = *connections[c];
      latency[c].reserve(requests);
      // oracle clients start at different decisions; a tracked session plays its episode in order
      const size_t offset = tracked ? 0 : size_t(c) * 7919;
      for (int i = 0; i < requests; ++i) {
        const size_t k = (offset + i) % acts.size();
        const auto a = Clock::now();
        if (tracked) {
          httplib::Result r = client.Post("/v1/track", track_bodies[c][k], "application/json");
          if (!r || r->status != 200) ++errors[c];
          track_latency[c].push_back(ms(a, Clock::now()));
        }
        const auto b = Clock::now();
        httplib::Result r = client.Post("/v1/act", act_bodies[c][k], "application/json");
        const auto e = Clock::now();
        if (!r || r->status != 200) ++errors[c];
        latency[c].push_back(ms(b, e));
        decision[c].push_back(ms(a, e));
      }
    });
  }
  for (std::thread& t : threads) t.join();
  n.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  n.rss_after = hrc::ResidentMemoryBytes();
  n.slow_drops = slow_clients.drops();
  connections.clear();  // the server's workers hold idle keep-alive connections until closed
  server.Stop();
  listener.join();
  std::vector<double> all, all_track, all_decision;
  for (int c = 0; c < clients; ++c) {
    all.insert(all.end(), latency[c].begin(), latency[c].end());
    all_track.insert(all_track.end(), track_latency[c].begin(), track_latency[c].end());
    all_decision.insert(all_decision.end(), decision[c].begin(), decision[c].end());
    n.errors += errors[c];
  }
  n.requests = static_cast<long>(all.size());
  n.per_s = n.requests / n.wall_s;
  std::tie(n.p50_ms, n.p99_ms) = Quantiles(&all);
  n.max_ms = all.back();
  std::tie(n.track_p50_ms, n.track_p99_ms) = Quantiles(&all_track);
  n.decision_p99_ms = Quantiles(&all_decision).second;
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Benchmark the HRC Twin: physics steps/s against MuJoCo's own stepping of the "
      "same MJCF, and decisions/s in both fidelity modes on one and all threads."};
  hrc_app::CommonOptions common;
  std::string json_path;
  int episodes = 4, steps = 200000, threads = 0, repeats = 2, learner_envs = 8, learner_updates = 2;
  uint64_t seed = 5000;
  app.add_option("--json", json_path, "write the figures as JSON");
  app.add_option("--episodes", episodes, "greedy episodes per measurement")
      ->check(CLI::Range(1, 1000));
  app.add_option("--steps", steps, "physics steps for the testspeed reference")
      ->check(CLI::Range(1000, 100000000));
  app.add_option("--threads", threads, "threads of the all-threads runs (0: all cores)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--seed", seed, "seed of the first episode")->check(hrc_app::SeedCheck());
  app.add_option("--learner-envs", learner_envs, "environments of the learner measurement")
      ->check(CLI::Range(1, 1024));
  app.add_option("--learner-updates", learner_updates, "PPO iterations per learner measurement")
      ->check(CLI::Range(1, 1000));
  int render_frames = 300, planner_decisions = 40;
  app.add_option("--planner-decisions", planner_decisions,
                 "decisions of the rollout planner timed for its latency")
      ->check(CLI::Range(1, 100000));
  app.add_option("--render-frames", render_frames,
                 "frames of the render measurement (render.width x render.height; 0: skip)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--repeats", repeats, "interleaved rounds; the best of each figure is reported")
      ->check(CLI::Range(1, 100));
  std::string serve_policy;
  int serve_clients = 8, serve_requests = 5000, serve_slow = 0;
  app.add_option("--serve-load", serve_policy,
                 "instead: load-test hrc_serve serving this run folder or checkpoint "
                 "(--serve-clients x --serve-requests act requests over loopback)");
  app.add_option("--serve-clients", serve_clients, "concurrent clients of --serve-load")
      ->check(CLI::Range(1, 256));
  app.add_option("--serve-requests", serve_requests, "requests per client of --serve-load")
      ->check(CLI::Range(1, 10000000));
  app.add_option("--serve-slow", serve_slow,
                 "broken clients connected during --serve-load, each sending a request one "
                 "byte every 100 ms")
      ->check(CLI::Range(0, 200));
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    hrc::Config config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, config)) return 0;
    hrc::CheckEnvironment(config);  // the cell, its stopping table and trace fit the config
    if (!json_path.empty()) hrc::PrepareOutputFile("--json", json_path);
    if (!serve_policy.empty()) {
      std::fprintf(stderr, "serve: %d clients x %d requests to hrc_serve (%s)...\n", serve_clients,
                   serve_requests, serve_policy.c_str());
      const ServeNumbers n =
          MeasureServe(config, serve_policy, serve_clients, serve_requests, serve_slow, seed);
      nlohmann::ordered_json j;
      j["machine"] = {{"cpu", CpuName()}, {"threads", hrc::HardwareThreads()}};
      j["serve"] = {{"policy", serve_policy},
                    {"clients", serve_clients},
                    {"requests", n.requests},
                    {"errors", n.errors},
                    {"wall_s", n.wall_s},
                    {"requests_per_s", n.per_s},
                    {"latency_p50_ms", n.p50_ms},
                    {"latency_p99_ms", n.p99_ms},
                    {"latency_max_ms", n.max_ms},
                    {"rss_before_bytes", n.rss_before},
                    {"rss_after_bytes", n.rss_after},
                    {"slow_clients", serve_slow},
                    {"slow_clients_connected", n.slow_connected},
                    {"slow_client_drops", n.slow_drops}};
      if (config.perception.mode == hrc::PerceptionMode::kTracked) {
        j["serve"]["layout"] = "tracked";
        j["serve"]["track_latency_p50_ms"] = n.track_p50_ms;
        j["serve"]["track_latency_p99_ms"] = n.track_p99_ms;
        j["serve"]["decision_latency_p99_ms"] = n.decision_p99_ms;
        j["serve"]["track_body_mean_bytes"] = n.track_bytes;
        j["serve"]["track_ticks_mean"] = n.track_ticks;
      }
      const std::string text = j.dump(2) + "\n";
      std::cout << text;
      if (!json_path.empty()) hrc::WriteFileAtomic(json_path, text);
      return n.errors == 0 ? 0 : 1;
    }
    const int all = threads > 0 ? threads : hrc::HardwareThreads();
    auto cell = hrc::CellModel::ForConfig(config.env);
    // mujoco-testspeed reads a file: the embedded cell goes to one of this process's own
    // (checked, removed at the end), never a fixed path that two benches would share
    std::string mjcf_path = config.env.mjcf;
    struct RemoveAtEnd {
      std::string path;
      ~RemoveAtEnd() {
        if (!path.empty()) std::remove(path.c_str());
      }
    } scratch;
    if (mjcf_path.empty()) {
      mjcf_path = (std::filesystem::temp_directory_path() /
                   ("hrc_bench_cell." + std::to_string(getpid()) + ".xml"))
                      .string();
      hrc::WriteFileAtomic(mjcf_path, hrc::DefaultCellXml());
      scratch.path = mjcf_path;
    }

    // reference and twin interleaved in the same run, `repeats` rounds; the best of each
    // figure counts (these machines are noisy; the best is the least disturbed)
    hrc::Config dyn = config, kin = config;
    dyn.env.physics = hrc::Physics::kDynamic;
    kin.env.physics = hrc::Physics::kKinematic;
    // the kinematic mode without skipping free ticks, for the skip's speed-up in the same run
    hrc::Config kin_ticked = kin;
    kin_ticked.env.skip_free_ticks = false;
    double cli = -1;
    ModeNumbers dyn1, kin1, dynN, kinN, kin1_ticked;
    auto best = [](ModeNumbers* keep, const ModeNumbers& n) {
      if (n.decisions_per_s > keep->decisions_per_s) *keep = n;
    };
    for (int round = 0; round < repeats; ++round) {
      std::fprintf(stderr,
                   "round %d/%d: testspeed reference, dynamic and kinematic modes on 1 "
                   "and %d threads...\n",
                   round + 1, repeats, all);
      cli = std::max(cli, CliTestspeed(mjcf_path, steps));
      best(&dyn1, Measure(dyn, episodes, 1, seed));
      best(&dynN, Measure(dyn, episodes * all, all, seed));
      best(&kin1, Measure(kin, episodes, 1, seed));
      best(&kin1_ticked, Measure(kin_ticked, episodes, 1, seed));
      best(&kinN, Measure(kin, episodes * all, all, seed));
    }
    std::fprintf(stderr, "paired physics rounds: reference vs twin dynamic mode...\n");
    PairedPhysics paired = PairedPhysicsRate(dyn, cell, 40, 20000, seed);

    std::fprintf(stderr, "learner: %d PPO iterations of %d envs x %d steps, 1 and %d threads...\n",
                 learner_updates, learner_envs, config.learner.n_steps, all);
    LearnerNumbers learn1 = MeasureLearner(kin, learner_envs, 1, learner_updates);
    LearnerNumbers learnN = MeasureLearner(kin, learner_envs, all, learner_updates);
    const hrc::UpdateFloor floor =
        hrc::MeasureUpdateFloor(config.learner, hrc::ObsDim(cell->cell(), config.perception.mode),
                                cell->cell().num_actions());

    // rendering: frames of a greedy episode at the configured size, with and without the
    // H.264 encoding (a video in /tmp)
    RenderNumbers render;
    if (render_frames > 0) {
      std::fprintf(stderr, "render: %d frames at %dx%d...\n", render_frames, config.render.width,
                   config.render.height);
      render = MeasureRender(kin, render_frames, seed);
    }

    std::fprintf(stderr,
                 "planner: decision latency of rollout (K %d, H %g s), 1 and %d threads...\n",
                 config.planner.copies, config.planner.horizon_s, all);
    PlannerNumbers plan1 = MeasurePlanner(kin, 1, planner_decisions, seed, 1);
    PlannerNumbers planN = MeasurePlanner(kin, all, planner_decisions, seed, 1);
    const int depth = config.planner.tree_depth;
    std::fprintf(stderr,
                 "planner: decision latency of tree (depth %d, width %d), 1 and %d threads...\n",
                 depth, config.planner.tree_width, all);
    PlannerNumbers tree1 = MeasurePlanner(kin, 1, planner_decisions, seed, depth);
    PlannerNumbers treeN = MeasurePlanner(kin, all, planner_decisions, seed, depth);

    std::fprintf(stderr, "state: snapshot + restore of an environment...\n");
    StateNumbers state_kin = MeasureState(kin, seed), state_dyn = MeasureState(dyn, seed);

    nlohmann::ordered_json j;
    j["machine"] = {{"cpu", CpuName()}, {"threads", all}};
    j["mjcf"] = cell->source();
    j["testspeed_steps_per_s"] = paired.reference;
    j["mujoco_testspeed_cli_steps_per_s"] = cli;
    j["physics_steps_per_s"] = paired.twin;
    j["physics_vs_testspeed"] = paired.ratio;
    j["kinematic_every_tick"] = {
        {"one_thread", Json(kin1_ticked)},
        {"skip_speedup", kin1.decisions_per_s / kin1_ticked.decisions_per_s}};
    j["kinematic"] = {{"one_thread", Json(kin1)},
                      {"all_threads", Json(kinN)},
                      {"scaling", kinN.decisions_per_s / kin1.decisions_per_s}};
    j["dynamic"] = {{"one_thread", Json(dyn1)},
                    {"all_threads", Json(dynN)},
                    {"scaling", dynN.decisions_per_s / dyn1.decisions_per_s}};
    j["learner"] = {
        {"envs", learner_envs},
        {"n_steps", config.learner.n_steps},
        {"one_thread", Json(learn1)},
        {"all_threads", Json(learnN)},
        {"collect_scaling", learnN.collect_samples_per_s / learn1.collect_samples_per_s},
        {"update_flops_per_sample_epoch", floor.flops_per_sample},
        {"gemm_gflops", floor.gemm_gflops},
        {"update_floor_samples_per_s", floor.samples_per_s(config.learner.n_epochs)},
        {"update_vs_floor",
         learn1.update_samples_per_s / floor.samples_per_s(config.learner.n_epochs)}};
    j["planner"] = {{"copies", config.planner.copies},
                    {"horizon_s", config.planner.horizon_s},
                    {"safety_window_s", config.planner.safety_window_s},
                    {"base", "greedy"},
                    {"one_thread", Json(plan1)},
                    {"all_threads", Json(planN)}};
    j["tree"] = {{"depth", depth},
                 {"width", config.planner.tree_width},
                 {"one_thread", Json(tree1)},
                 {"all_threads", Json(treeN)}};
    j["state"] = {{"snapshot_restore_us_kinematic", state_kin.snapshot_restore_us},
                  {"snapshot_restore_us_dynamic", state_dyn.snapshot_restore_us},
                  {"snapshot_us", state_kin.snapshot_us},
                  {"physics_state_bytes", state_kin.state_bytes},
                  {"env_bytes", state_kin.env_bytes},
                  {"shared_model_bytes", state_kin.shared_model_bytes}};
    j["render"] = {{"width", config.render.width},
                   {"height", config.render.height},
                   {"camera", config.render.camera},
                   {"frames", render.frames},
                   {"render_frames_per_s", render.render_fps},
                   {"with_encoding_frames_per_s", render.overall_fps}};
    const std::string text = j.dump(2) + "\n";
    std::cout << text;
    if (!json_path.empty()) hrc::WriteFileAtomic(json_path, text);
    return 0;
  });
}
