// Shared command-line plumbing of the HRC Twin apps: --config, --set and clear error exits.
#ifndef HRC_APPS_APP_COMMON_H_
#define HRC_APPS_APP_COMMON_H_

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/base/config.h"
#include "hrc/base/file_io.h"
#include "hrc/base/text.h"
#include "hrc/env/policy.h"
#include "hrc/eval/eval.h"
#include "hrc/learner/distributed.h"
#include "hrc/learner/ppo.h"
#include "hrc/learner/registry.h"
#include "hrc/learner/train.h"
#include "hrc/plan/rollout.h"
#include "hrc/render/plot.h"
#include "hrc/render/video.h"
#include "hrc/twin/cell_model.h"

namespace hrc_app {

// The exit codes of every app (docs/apps.md, "Exit codes").
enum ExitCode : int {
  kExitOk = 0,
  kExitRegression = 1,  // hrc_eval --baseline: a metric is outside its tolerance
  kExitBadInput = 2,    // command line, config, MJCF, policy, checkpoint or run folder refused
  kExitIoFault = 3,     // a file cannot be read or written (disk full, permissions), or a fault
  kExitBusy = 4,        // the run folder is locked by another process
};

// A command line that cannot be acted on (exit kExitBadInput).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The options every app has.
struct CommonOptions {
  std::string config_file;
  std::vector<std::string> overrides;
  bool print_config = false;
  bool list_keys = false;
};

// Adds --config, --set and --print-config to `app`.
inline void AddCommonOptions(CLI::App* app, CommonOptions* o) {
  app->add_option("--config", o->config_file,
                  "YAML config file applied over the embedded defaults");
  app->add_option("--set", o->overrides, "override a key: --set section.key=value (repeatable)")
      ->take_all();
  app->add_flag("--print-config", o->print_config, "print the resolved config as YAML and exit");
  app->add_flag("--list-keys", o->list_keys,
                "print every config key with its accepted values as Markdown and exit");
}

// Handles --print-config and --list-keys; returns true if the app should exit.
inline bool PrintRequested(const CommonOptions& o, const hrc::Config& config) {
  if (o.print_config) std::fputs(hrc::ToYaml(config).c_str(), stdout);
  if (o.list_keys) {
    std::printf("| key | accepted | value |\n|---|---|---|\n");
    for (const auto& k : hrc::DescribeConfig(config)) {
      std::string range = k.range;  // escape the alternatives' bars inside a table cell
      for (size_t at = range.find(" | "); at != std::string::npos; at = range.find(" | ", at + 4)) {
        range.replace(at, 3, " \\| ");
      }
      std::printf("| `%s` | %s | %s |\n", k.key.c_str(), range.c_str(),
                  k.value.empty() ? "\"\"" : k.value.c_str());
    }
  }
  return o.print_config || o.list_keys;
}

// Throws if the plot `png` (the value of --png; nothing if empty) cannot be drawn because
// gnuplot is missing, naming the package to install (before any work starts).
inline void RequireGnuplot(const std::string& png) {
  if (!png.empty() && !hrc::GnuplotAvailable()) {
    throw std::runtime_error("--png needs gnuplot (apt-get install -y gnuplot-nox)");
  }
}

// Makes the output `target` of `outputs` with `write`, a writer of its own (a plot, a video)
// given the path to write to: the temporary file that `outputs` commits as `target` with the
// others. Its errors name `target`, not the temporary file.
template <typename F>
void WriteStaged(hrc::OutputSet* outputs, const std::string& target, F&& write) {
  const std::string staged = outputs->Stage(target);
  auto named = [&](const char* what) {
    std::string m = what;
    for (size_t at = m.find(staged); at != std::string::npos; at = m.find(staged, at)) {
      m.replace(at, staged.size(), target);
      at += target.size();
    }
    return m;
  };
  try {
    write(staged);
  } catch (const hrc::PlotError& e) {
    throw hrc::PlotError(named(e.what()));
  } catch (const hrc::VideoError& e) {
    throw hrc::VideoError(named(e.what()));
  }
}

// Loads the config described by `o` (throws hrc::ConfigError).
inline hrc::Config LoadConfig(const CommonOptions& o) {
  return hrc::LoadConfig(o.config_file, o.overrides);
}

// Loads the config described by `o` with `profile` (a YAML file) applied after --config and
// before --set (throws hrc::ConfigError).
inline hrc::Config LoadConfigWithProfile(const CommonOptions& o, const std::string& profile) {
  hrc::Config c = hrc::LoadConfig(o.config_file, {});
  hrc::ApplyYamlFile(profile, &c);
  for (const std::string& assignment : o.overrides) hrc::ApplyOverride(assignment, &c);
  hrc::Validate(c);
  return c;
}

// Returns the *.yaml files of folder `dir`, sorted. Throws UsageError if it is no folder or
// holds none.
inline std::vector<std::string> ProfileFiles(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw UsageError("--profiles " + dir + ": not a folder");
  }
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") {
      files.push_back(entry.path().string());
    }
  }
  if (ec) throw UsageError("--profiles " + dir + ": cannot list (" + ec.message() + ")");
  if (files.empty()) throw UsageError("--profiles " + dir + ": no *.yaml profile in it");
  std::sort(files.begin(), files.end());
  return files;
}

// Returns the bearer token in `path` (trailing whitespace dropped). Throws UsageError if it
// cannot be read or is empty.
inline std::string ReadTokenFile(const std::string& path) {
  std::string token;
  try {
    token = hrc::ReadFile(path, "token file");
  } catch (const hrc::IoError& e) {
    throw UsageError(std::string("--token-file ") + e.what());
  }
  while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) {
    token.pop_back();
  }
  if (token.empty()) throw UsageError("--token-file " + path + ": empty");
  return token;
}

// Returns the registered policy names as one comma-separated list (help texts).
inline std::string PolicyNameList() { return hrc::RegisteredPolicyNames(); }

// Returns a factory for the --policy `policy` from the library's registry (hrc::ResolvePolicy).
inline hrc::PolicyFactory ResolvePolicy(const std::string& policy, const hrc::Config& config) {
  return hrc::ResolvePolicy(policy, config, "--policy");
}

// Returns a short display name for `policy` (hrc::PolicyLabel).
inline std::string PolicyLabel(const std::string& policy) { return hrc::PolicyLabel(policy); }

// Parses the command line; returns an exit code if the app should stop (0 after --help, 2 with
// one error line for a bad command line), else nothing.
inline std::optional<int> Parse(CLI::App* app, int argc, char** argv) {
  try {
    app->parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app->exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app->exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "error: %s (see --help)\n", hrc::PrintableLine(e.what()).c_str());
    return kExitBadInput;
  }
  return std::nullopt;
}

// A CLI11 check that the option's text is a seed: a decimal integer in [0, 2^64 - 1] (CLI11
// alone wraps "-1" and saturates larger values).
inline const CLI::Validator& SeedCheck() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        const std::string rule =
            "expected an integer in [0, 18446744073709551615], got '" + text + "'";
        if (text.empty() || text.size() > 20) return rule;
        for (char c : text) {
          if (c < '0' || c > '9') return rule;
        }
        errno = 0;
        std::strtoull(text.c_str(), nullptr, 10);
        return errno == ERANGE ? rule : std::string();
      },
      "SEED");
  return check;
}

// Returns the exit code of an error of the kind of `e`.
inline int ExitCodeOf(const std::exception& e) {
  if (dynamic_cast<const hrc::BusyError*>(&e)) return kExitBusy;
  if (dynamic_cast<const hrc::IoError*>(&e)) return kExitIoFault;
  if (dynamic_cast<const hrc::ConfigError*>(&e) || dynamic_cast<const hrc::ModelError*>(&e) ||
      dynamic_cast<const hrc::CellError*>(&e) || dynamic_cast<const hrc::CheckpointError*>(&e) ||
      dynamic_cast<const hrc::RunFolderError*>(&e) || dynamic_cast<const UsageError*>(&e) ||
      dynamic_cast<const hrc::PolicyNameError*>(&e) || dynamic_cast<const hrc::LaunchError*>(&e)) {
    return kExitBadInput;
  }
  return kExitIoFault;  // anything else is a fault
}

// Runs `body`, turning every error into one clear line on stderr and the exit code of its kind.
template <typename F>
int Run(F&& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", hrc::PrintableLine(e.what()).c_str());
    return ExitCodeOf(e);
  } catch (...) {
    std::fprintf(stderr, "error: an unknown fault\n");
    return kExitIoFault;
  }
}

}  // namespace hrc_app

#endif  // HRC_APPS_APP_COMMON_H_
