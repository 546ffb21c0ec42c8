// hrc_train: trains a Masked-PPO scheduling policy on N parallel copies of the cell twin.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "app_common.h"
#include "hrc/learner/distributed.h"
#include "hrc/learner/ppo.h"
#include "hrc/learner/train.h"
#include "hrc/render/plot.h"

int main(int argc, char** argv) {
  CLI::App app{"Train a Masked-PPO scheduling policy on parallel copies of the HRC Twin cell."};
  hrc_app::CommonOptions common;
  hrc::TrainOptions o;
  long steps = 0;
  std::string resume;
  app.add_option("--envs", o.envs, "environment copies")->check(CLI::Range(1, 4096));
  app.add_option("--threads", o.threads, "environment threads (0: all cores)")
      ->check(CLI::Range(0, 1024));
  app.add_option("--steps", steps, "total environment steps (overrides learner.total_steps)")
      ->check(CLI::Range(1L, 100000000000L));
  app.add_option("--seed", o.seed, "seed: weights, sampling and env i's episodes seed+i+N*k")
      ->check(hrc_app::SeedCheck());
  app.add_option("--out", o.out_dir, "run folder (config, metrics.csv, checkpoint.pt, eval)");
  app.add_option("--resume", resume,
                 "continue the run in this folder from its checkpoint, with its own config, "
                 "envs and seed (--steps may extend it)");
  app.add_flag("--force", o.force, "replace the run already in --out (its files are removed)");
  bool no_eval = false, quiet = false;
  app.add_flag("--no-eval", no_eval, "skip the final evaluation against the baselines");
  app.add_flag("--quiet", quiet, "no live progress line");
  hrc_app::AddCommonOptions(&app, &common);
  if (auto code = hrc_app::Parse(&app, argc, argv)) return *code;

  const int code = hrc_app::Run([&] {
    if (!resume.empty()) {
      // a run resumes as it started: what would change it is refused, not ignored
      for (const char* flag : {"--out", "--envs", "--seed", "--config", "--set", "--force"}) {
        if (app.count(flag) > 0) {
          throw hrc_app::UsageError(std::string(flag) +
                                    " cannot be given with --resume: the run "
                                    "continues with the config, envs and seed stored in " +
                                    resume + " (only --steps, --threads, --no-eval, --quiet)");
        }
      }
      o.out_dir = resume;
      o.resume = true;
    }
    o.config = hrc_app::LoadConfig(common);
    if (hrc_app::PrintRequested(common, o.config)) return 0;
    o.steps = steps;
    if (!o.resume && o.config.learner.imitation_rounds > 0) {
      try {
        o.teacher = hrc::ResolvePolicy(o.config.learner.imitation_teacher, o.config,
                                       "config: key 'learner.imitation_teacher':");
      } catch (const hrc::PolicyNameError& e) {
        throw hrc::ConfigError(e.what());
      }
    }
    o.evaluate = !no_eval;
    o.progress = !quiet;
    // data-parallel when started by torchrun (or with RANK, WORLD_SIZE, ... set by hand)
    const hrc::ProcessGroupInfo info = hrc::ProcessGroupFromEnvironment();
    std::unique_ptr<hrc::Collective> group;
    if (info.world_size > 1) {
      group = hrc::JoinProcessGroup(info, o.config.distributed.timeout_s);
      o.group = group.get();
      // the machine's cores shared among the ranks it runs
      if (o.threads == 0) o.threads = std::max(1, hrc::HardwareThreads() / info.local_world_size);
    }
    hrc::TrainResult r;
    try {
      r = hrc::Train(o);
    } catch (const std::exception& e) {
      if (group) group->ReportFailure(e.what());
      throw;
    }
    if (r.rank != 0) return 0;  // rank 0 reports for the run
    std::fprintf(stderr,
                 "run %s: %ld steps in %.1f s wall (imitation %.1f s, collect %.1f s, update "
                 "%.1f s)\n",
                 r.run_dir.c_str(), r.timesteps, r.wall_s, r.imitation_s, r.collect_s, r.update_s);
    if (group) {
      std::fprintf(stderr, "data-parallel: %d ranks x %d envs, %.1f s in collectives (rank 0)\n",
                   r.world_size, o.envs, r.comm_s);
    }
    // the learning curves; a missing gnuplot costs the picture, not the run
    std::string png = r.run_dir + "/learning_curves.png";
    try {
      hrc::PlotLearningCurves({{r.run_dir, r.run_dir + "/metrics.csv"}}, png,
                              "Masked PPO learning curves");
      std::fprintf(stderr, "wrote %s\n", png.c_str());
    } catch (const hrc::PlotError& e) {
      std::fprintf(stderr, "warning: no learning-curve plot: %s\n", e.what());
    }
    if (!r.evaluation.empty()) std::cout << hrc::MarkdownTable(r.evaluation);
    return 0;
  });
  if (code != 0) {
    // a rendezvous that did not complete leaves libtorch's joining thread behind, in a wait of
    // its own: end without running destructors under it (every output is written and synced)
    std::fflush(nullptr);
    std::_Exit(code);
  }
  return code;
}
