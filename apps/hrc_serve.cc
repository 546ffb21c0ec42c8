// hrc_serve: a trained scheduling policy as an HTTP/JSON service a cell controller can call
// (docs/serving.md).
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "app_common.h"
#include "hrc/base/text.h"
#include "hrc/env/env.h"
#include "hrc/env/policy.h"
#include "hrc/serve/cell_state.h"
#include "hrc/serve/openapi.h"
#include "hrc/serve/server.h"
#include "hrc/serve/track_session.h"

namespace {

std::atomic<bool> g_reload{false}, g_stop{false}, g_listen_done{false};

// how long a stop waits for the requests in flight
constexpr auto kStopGrace = std::chrono::seconds(2);

void OnSignal(int signal) {
  if (signal == SIGHUP) {
    g_reload = true;
  } else {
    g_stop = true;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Serve a trained scheduling policy over HTTP/JSON to a cell controller."};
  hrc_app::CommonOptions common;
  hrc::ServerOptions o;
  std::string token_file;
  bool example = false, example_track = false, openapi = false;
  app.add_option("--policy", o.policy, "run folder or checkpoint file of a trained policy");
  app.add_flag("--example-request", example,
               "print a valid POST /v1/act body (the cell state at the start of an episode; "
               "tracked mode: after the first step, for session cell-1) and exit");
  app.add_flag("--example-track", example_track,
               "tracked mode: print the POST /v1/track body that starts session cell-1 and "
               "streams the first step's ticks (post it before --example-request's body) and "
               "exit");
  app.add_flag("--openapi", openapi,
               "print the OpenAPI 3.1 document of the config's layout (GET /v1/openapi.json) "
               "and exit");
  app.add_option("--host", o.host, "address to bind (beyond loopback: --token-file needed)");
  app.add_option("--port", o.port, "port (0: any free one, printed)")->check(CLI::Range(0, 65535));
  app.add_option("--token-file", token_file,
                 "file holding the bearer token every request must carry");
  app.add_option("--threads", o.threads, "requests handled at once (connections do not count)")
      ->check(CLI::Range(1, 256));
  app.add_option("--max-connections", o.max_connections,
                 "connections open at once (one more gets 503)")
      ->check(CLI::Range(1, 4096));
  app.add_option("--keep-alive", o.keep_alive_s, "s an idle connection stays open")
      ->check(CLI::Range(0.1, 3600.0));
  app.add_option("--max-body", o.max_body_bytes, "largest request body, bytes")
      ->check(CLI::Range(size_t(256), size_t(64) << 20));
  app.add_option("--max-header", o.max_header_bytes,
                 "longest request line and header fields, bytes (else 431)")
      ->check(CLI::Range(size_t(1024), size_t(1) << 20));
  app.add_option("--read-timeout", o.read_timeout_s,
                 "s a request may take to arrive whole, from its first byte (else 408)")
      ->check(CLI::Range(0.01, 600.0));
  app.add_option("--max-sessions", o.max_sessions,
                 "tracked mode: cell sessions (goal filters) live at once")
      ->check(CLI::Range(1, 100000));
  app.add_option("--session-ttl", o.session_ttl_s,
                 "tracked mode: s after which an unused session is forgotten")
      ->check(CLI::Range(1.0, 1e7));
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  return hrc_app::Run([&] {
    // a run folder's own config (perception mode, goal filter, line capacities) unless --config
    const std::filesystem::path run_config = std::filesystem::path(o.policy) / "config.yaml";
    if (common.config_file.empty() && !o.policy.empty() &&
        hrc::KindOfPath(o.policy) == hrc::PathKind::kFolder &&
        hrc::KindOfPath(run_config.string()) == hrc::PathKind::kFile) {
      common.config_file = run_config.string();
      std::fprintf(stderr, "config: %s (the run's; --config FILE for another)\n",
                   common.config_file.c_str());
    }
    hrc::Config config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, config)) return 0;
    const bool tracked = config.perception.mode == hrc::PerceptionMode::kTracked;
    if (example_track && !tracked) {
      throw hrc_app::UsageError("--example-track: only in tracked mode (--set " +
                                std::string("perception.mode=tracked)"));
    }
    if (openapi) {
      const auto cell = hrc::Cell::Load(config.env.cell);
      std::printf("%s\n", hrc::OpenApiDocument(*cell, config.perception.mode, "unserved",
                                               o.max_body_bytes, !token_file.empty())
                              .dump(2)
                              .c_str());
      return 0;
    }
    if (example || example_track) {
      auto cell = hrc::CellModel::ForConfig(config.env);
      hrc::Env env(cell, std::make_shared<const hrc::Planner>(cell, config.robot), config);
      hrc::ResetResult r = env.Reset(1);
      if (!tracked) {
        std::printf("%s\n", hrc::ActRequest(env, r.action_mask).dump().c_str());
        return 0;
      }
      // the session starts at the episode's start and streams the ticks of a first step
      nlohmann::json track = {{"session", "cell-1"}, {"start", hrc::TrackStartToJson(env)}};
      hrc::ProcessState sent = env.twin().state();
      hrc::GreedyPolicy greedy;
      hrc::StepResult st = env.Step(greedy.Act(env, r.obs, r.action_mask));
      const hrc::PerceptionLog& log = env.perception_log();
      track["ticks"] = hrc::TrackTicksToJson(log, 0, static_cast<int>(log.ticks.size()),
                                             env.twin().process(), &sent);
      nlohmann::json act = hrc::ActRequest(env, st.action_mask);
      act["session"] = "cell-1";
      std::printf("%s\n", (example_track ? track : act).dump().c_str());
      return 0;
    }
    if (o.policy.empty()) throw hrc_app::UsageError("--policy is required");
    if (!token_file.empty()) o.token = hrc_app::ReadTokenFile(token_file);
    if (hrc::KindOfPath(o.policy) == hrc::PathKind::kMissing) {
      throw hrc_app::UsageError("--policy '" + o.policy +
                                "': no such checkpoint or run folder (hrc_serve serves trained "
                                "policies; baselines read the twin)");
    }
    std::unique_ptr<hrc::PolicyServer> server;
    try {
      server = std::make_unique<hrc::PolicyServer>(config, o);
    } catch (const std::invalid_argument& e) {
      throw hrc_app::UsageError(e.what());
    }
    signal(SIGHUP, OnSignal);
    signal(SIGINT, OnSignal);
    signal(SIGTERM, OnSignal);
    signal(SIGPIPE, SIG_IGN);
    // SIGHUP reloads the policy from disk; SIGINT/SIGTERM stop the server
    std::thread watcher([&] {
      while (!g_stop) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (g_reload.exchange(false)) {
          try {
            std::fprintf(stderr, "reloaded: serving %s\n", server->Reload().c_str());
          } catch (const std::exception& e) {
            std::fprintf(stderr, "reload refused, still serving %s: %s\n",
                         server->policy_id().c_str(), hrc::PrintableLine(e.what()).c_str());
          }
        }
      }
      // again until Listen has returned: a stop that lands while it binds is not lost. Requests
      // in flight get the grace period to finish; a handler still running after it does not
      // hold the exit (idle connections close within ~0.1 s of the stop)
      const auto deadline = std::chrono::steady_clock::now() + kStopGrace;
      while (!g_listen_done) {
        server->Stop();
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        if (std::chrono::steady_clock::now() > deadline && !g_listen_done) {
          std::fprintf(stderr,
                       "stopped after a %d s grace period (requests still in flight dropped)\n",
                       static_cast<int>(kStopGrace.count()));
          std::fflush(stderr);
          std::_Exit(0);
        }
      }
    });
    std::thread announce([&] {
      if (const int port = server->WaitUntilListening()) {
        std::fprintf(stderr, "serving %s on http://%s:%d (POST /v1/act%s, GET /v1/schema)\n",
                     server->policy_id().c_str(), o.host.c_str(), port,
                     tracked ? ", POST /v1/track" : "");
      }
    });
    try {
      server->Listen();
    } catch (...) {
      g_stop = true;
      g_listen_done = true;
      announce.join();
      watcher.join();
      throw;
    }
    g_stop = true;
    g_listen_done = true;
    announce.join();
    watcher.join();
    return 0;
  });
}
