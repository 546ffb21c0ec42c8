// The apps' handling of bad input (docs/apps.md): one clear message and a non-zero exit.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "app_runner.h"
#include "hrc/env/observation.h"

namespace {

using hrc_test::Outcome;
using hrc_test::RunApp;
using hrc_test::RunCommand;
using hrc_test::Temp;

// bad input: exit 2 and one line holding `message`
void ExpectError(const std::string& args, const std::string& message) {
  hrc_test::ExpectFailure(args, hrc_test::kExitBadInput, {message});
}

TEST(AppsTest, MissingConfigFile) {
  ExpectError("hrc_eval --config /nonexistent.yaml", "/nonexistent.yaml: cannot read config file");
}

TEST(AppsTest, MalformedConfig) {
  std::string path = Temp("malformed.yaml", "ssm: {v_human: 1.6\n");
  ExpectError("hrc_eval --config " + path, path + ": malformed YAML at line");
}

TEST(AppsTest, UnknownKey) {
  std::string path = Temp("unknown.yaml", "ssm:\n  v_hman: 1.6\n");
  ExpectError("hrc_eval --config " + path, path + ": unknown key 'ssm.v_hman'");
}

TEST(AppsTest, WrongType) {
  ExpectError("hrc_eval --set process.crate_capacity=four",
              "key 'process.crate_capacity' expects an integer in [1, 4], got 'four'");
}

TEST(AppsTest, OutOfRangeValue) {
  std::string path = Temp("range.yaml", "ssm:\n  v_human: 50\n");
  ExpectError("hrc_eval --config " + path,
              path + ": key 'ssm.v_human' expects a number in [0, 5], got '50'");
}

TEST(AppsTest, MissingMjcf) {
  ExpectError("hrc_eval --set env.mjcf=/nonexistent/cell.xml",
              "/nonexistent/cell.xml: cannot read MJCF file");
}

TEST(AppsTest, MalformedMjcf) {
  std::string path = Temp("broken.xml", "<mujoco><worldbody><geom type='box'/></mujoco>");
  ExpectError("hrc_eval --set env.mjcf=" + path, path + ": malformed MJCF");
}

TEST(AppsTest, UnknownPolicy) {
  ExpectError("hrc_eval --policy nosuch", "--policy 'nosuch': unknown policy");
}

TEST(AppsTest, BenchRejectsBadConfigToo) {
  ExpectError("hrc_bench --set ssm.model=fancy",
              "expects iso15066 | zones | iso15066_speed, got 'fancy'");
}

TEST(AppsTest, EvalWritesJsonAndTable) {
  std::string json = testing::TempDir() + "/eval.json";
  Outcome o = RunApp(
      "hrc_eval --policy greedy --episodes 2 --threads 2 --set env.time_limit_min=3 "
      "--json " +
      json);
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("| greedy | kinematic | 2 |"), std::string::npos) << o.output;
  std::ifstream in(json);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string obs_dim =
      "\"obs_dim\": " + std::to_string(hrc::ObsDim(hrc::PerceptionMode::kOracle));
  EXPECT_NE(text.find(obs_dim), std::string::npos) << text;
}

TEST(AppsTest, TrainRejectsBadLearnerConfig) {
  ExpectError("hrc_train --set learner.batch_size=0 --out " + testing::TempDir() + "/bad_run",
              "key 'learner.batch_size' expects an integer in [2, 1048576], got '0'");
}

TEST(AppsTest, ResumeWithoutCheckpoint) {
  ExpectError("hrc_train --resume /nonexistent/run",
              "--resume /nonexistent/run: no run to resume (no checkpoint.pt");
}

TEST(AppsTest, CorruptCheckpointForEval) {
  std::string path = Temp("corrupt.pt", "garbage");
  ExpectError("hrc_eval --policy " + path, path + ": not a HRC Twin checkpoint");
}

TEST(AppsTest, TrainWritesRunFolderAndResumes) {
  std::string dir = testing::TempDir() + "/app_run";
  std::filesystem::remove_all(dir);
  std::string common =
      " --envs 2 --quiet --no-eval --set learner.n_steps=32 --set learner.hidden=16 "
      "--set learner.checkpoint_every=1 --set env.time_limit_min=3 "
      "--set learner.imitation_rounds=0";
  Outcome first = RunApp("hrc_train --steps 64 --out " + dir + common);
  ASSERT_EQ(first.status, 0) << first.output;
  Outcome second = RunApp("hrc_train --steps 128 --quiet --no-eval --resume " + dir);
  ASSERT_EQ(second.status, 0) << second.output;
  EXPECT_NE(second.output.find("128 steps"), std::string::npos) << second.output;
  std::ifstream in(dir + "/metrics.csv");
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 1 + 2);  // header + 2 updates of 2 envs x 32 steps
  EXPECT_TRUE(std::ifstream(dir + "/config.yaml").good());
  EXPECT_TRUE(std::ifstream(dir + "/checkpoint.pt").good());
  // the learning curves are drawn at the end of every run
  std::ifstream png(dir + "/learning_curves.png", std::ios::binary);
  char magic[4] = {};
  png.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG") << second.output;
}

// a checkpoint written before environment states were encoded field by field (checkpoint
// version 3 with the environments' raw memory layout, by a build of the compiled palletizing
// cell) no longer resumes: its twin state (tag v1, that build's memory) has another layout than
// this build's, so the resume is refused as bad input naming the file, and the run folder is left
// as it was; its policy still evaluates
TEST(AppsTest, TrainRefusesACheckpointOfThePreviousEncoding) {
  const std::string run = testing::TempDir() + "/resume_previous";
  std::filesystem::remove_all(run);
  std::filesystem::copy(HRC_SOURCE_DIR "/tests/data/resume_v3_raw_env", run);
  ExpectError("hrc_train --resume " + run + " --steps 512 --quiet --no-eval",
              run +
                  "/checkpoint.pt: environment state: malformed or from another build of HRC "
                  "Twin");
  for (const char* file : {"checkpoint.pt", "metrics.csv", "config.yaml", "run.yaml"}) {
    EXPECT_EQ(hrc_test::Slurp(run + "/" + file),
              hrc_test::Slurp(std::string(HRC_SOURCE_DIR "/tests/data/resume_v3_raw_env/") + file))
        << file;
  }
  Outcome o = RunApp("hrc_eval --policy " + run + " --episodes 1 --set env.time_limit_min=1");
  EXPECT_EQ(o.status, 0) << o.output;
}

TEST(AppsTest, TrainImitatesATeacherBeforePpo) {
  std::string dir = testing::TempDir() + "/app_imitation";
  std::filesystem::remove_all(dir);
  Outcome o = RunApp("hrc_train --steps 64 --envs 2 --quiet --no-eval --out " + dir +
                     " --set learner.n_steps=32 --set learner.hidden=16 "
                     "--set env.time_limit_min=3 --set learner.imitation_rounds=2 "
                     "--set learner.imitation_steps=16 --set learner.imitation_teacher=greedy");
  ASSERT_EQ(o.status, 0) << o.output;
  std::ifstream in(dir + "/imitation.csv");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u);  // header + 2 rounds
  EXPECT_EQ(lines[0].rfind("round,samples,agreement", 0), 0u);
  EXPECT_EQ(lines[2].rfind("1,64,", 0), 0u) << lines[2];  // 2 rounds x 2 envs x 16 steps
  // a teacher that does not exist is bad input, named
  ExpectError(
      "hrc_train --steps 64 --out " + dir + "_bad --set learner.imitation_teacher=nope",
      "config: key 'learner.imitation_teacher': 'nope': unknown policy (known: random, greedy");
}

TEST(AppsTest, RenderRejectsOddSize) {
  std::string out = testing::TempDir() + "/odd.mp4";
  ExpectError("hrc_render --policy greedy --out " + out + " --width 641",
              "--width: key 'render.width' expects an even integer in [16, 4096], got '641'");
  ExpectError("hrc_render --policy greedy --out " + out + " --set render.height=479",
              "--set: key 'render.height' expects an even integer in [16, 4096], got '479'");
}

TEST(AppsTest, RenderRejectsUnknownCamera) {
  ExpectError("hrc_render --policy greedy --out " + testing::TempDir() + "/c.mp4 --camera fisheye",
              "render: camera 'fisheye': not in the model (cameras: overview, top, side)");
}

TEST(AppsTest, RenderRejectsMissingPolicy) {
  ExpectError("hrc_render --policy /nonexistent/run --out " + testing::TempDir() + "/p.mp4",
              "--policy '/nonexistent/run': unknown policy");
}

TEST(AppsTest, RenderNeedsAnOutput) {
  ExpectError("hrc_render --policy greedy", "nothing to write: give --out FILE.mp4");
}

TEST(AppsTest, RenderWritesVideoWithExpectedFrameCount) {
  std::string mp4 = testing::TempDir() + "/episode.mp4";
  std::string png = testing::TempDir() + "/timeline.png";
  Outcome o = RunApp("hrc_render --policy greedy --seed 3 --out " + mp4 +
                     " --width 64 --height 48 --fps 10 --max-seconds 5 --timeline " + png);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("50 frames 64x48 at 10 fps"), std::string::npos) << o.output;
  Outcome probe = RunCommand(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,pix_fmt,nb_read_frames -of csv=p=0 " +
      mp4);
  EXPECT_EQ(probe.output, "h264,yuv420p,50\n");
  EXPECT_TRUE(std::ifstream(png).good());
}

TEST(AppsTest, SweepRejectsBadSpecs) {
  ExpectError("hrc_sweep --policy greedy --sweep ssm.v_human=1:2",
              "--sweep 'ssm.v_human=1:2': expected key=start:stop:step with three numbers");
  ExpectError("hrc_sweep --policy greedy --sweep ssm.t_stop=0:1:0.5",
              "--sweep: key 'ssm.t_stop' expects a number in");
  ExpectError(
      "hrc_sweep --policy greedy --sweep ssm.v_human=1:2:1 --sweep ssm.t_stop=0.2:0.3:0.1 "
      "--sweep ssm.z_human=0:0.1:0.1",
      "--sweep: at most two keys, got 3");
  ExpectError("hrc_sweep --policy nosuch --sweep ssm.v_human=1:2:1",
              "--policy 'nosuch': unknown policy");
}

TEST(AppsTest, SweepWritesCsvPlotAndParetoFront) {
  std::string csv = testing::TempDir() + "/sweep.csv", png = testing::TempDir() + "/sweep.png";
  Outcome o = RunApp(
      "hrc_sweep --policy greedy --policy proactive-rule --sweep ssm.v_human=1.2:1.6:0.4 "
      "--sweep ssm.t_stop=0.25:0.25:0.1 --episodes 2 --csv " +
      csv + " --png " + png);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("| greedy | v_human=1.2 t_stop=0.25 |"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("Pareto front of proactive-rule: ["), std::string::npos) << o.output;
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("policy,physics,ssm.v_human,ssm.t_stop,episodes,", 0), 0u) << header;
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 4);
  EXPECT_TRUE(std::ifstream(png).good());
}

TEST(AppsTest, FrontierTablesPlotsAndRefusesBadPoints) {
  std::string csv = testing::TempDir() + "/frontier.csv",
              png = testing::TempDir() + "/frontier.png";
  Outcome o = RunApp(
      "hrc_frontier --point greedy --point rollout@planner.copies=2@reward.lambda=0.01 "
      "--point 'short|clairvoyant@planner.horizon_s=20' --bound short --episodes 2 --set "
      "process.order_crates_b=0 --csv " +
      csv + " --png " + png);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("| greedy | - |"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("| rollout | copies=2 lambda=0.01 |"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("| short | horizon_s=20 |"), std::string::npos) << o.output;
  // the bound is named by its point's name: the short point bounds itself
  const size_t short_row = o.output.find("| short | horizon_s=20 |");
  EXPECT_NE(o.output.substr(short_row, o.output.find('\n', short_row) - short_row)
                .find("+0.00 min (+0.0%)"),
            std::string::npos)
      << o.output;
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("policy,setting,physics,episodes,", 0), 0u) << header;
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 3);
  EXPECT_TRUE(std::ifstream(png).good());
  // a replot keeps the CSV's bound rows; --bound re-marks them (greedy bounds itself: +0.00)
  Outcome same = RunApp("hrc_frontier --replot " + csv);
  ASSERT_EQ(same.status, 0) << same.output;
  EXPECT_EQ(same.output, o.output.substr(o.output.find("| policy |")));
  Outcome rebound = RunApp("hrc_frontier --replot " + csv + " --bound greedy");
  ASSERT_EQ(rebound.status, 0) << rebound.output;
  const size_t greedy_row = rebound.output.find("| greedy | - |");
  ASSERT_NE(greedy_row, std::string::npos) << rebound.output;
  const std::string row =
      rebound.output.substr(greedy_row, rebound.output.find('\n', greedy_row) - greedy_row);
  EXPECT_NE(row.find("+0.00 min (+0.0%)"), std::string::npos) << row;
  EXPECT_NE(same.output, rebound.output);
  ExpectError("hrc_frontier --point rollout@planner.horizon_s=0",
              "--point: key 'planner.horizon_s' expects a number in [1, 3600], got '0'");
  ExpectError("hrc_frontier --point nosuch", "--policy 'nosuch': unknown policy");
  ExpectError("hrc_frontier --point greedy --bound nosuch",
              "--bound 'nosuch': no point has that policy or name");
  ExpectError("hrc_frontier --replot " + csv + " --bound nosuch",
              "--bound 'nosuch': no point has that policy or name");
}

TEST(AppsTest, ProfilesGiveOneRowPerProfileAndPolicy) {
  const std::string dir = testing::TempDir() + "/profiles";
  std::filesystem::remove_all(dir);  // a bad profile of an earlier run would stay
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/fast.yaml") << "human:\n  walk_speed: {min: 1.6, max: 1.8}\n";
  std::ofstream(dir + "/strict.yaml") << "ssm:\n  v_human: 2.2\n";
  std::ofstream(dir + "/notes.txt") << "not a profile\n";
  Outcome o = RunApp("hrc_eval --profiles " + dir +
                     " --policy greedy --policy proactive-rule --episodes 1 --set "
                     "process.order_crates_b=0");
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("| profile | policy |"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("| fast | greedy |"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("| strict | proactive-rule |"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("notes"), std::string::npos) << o.output;
  // a bad profile names its file and key; a folder without profiles is refused
  std::ofstream(dir + "/zbad.yaml") << "ssm:\n  v_human: -1\n";
  ExpectError("hrc_eval --profiles " + dir, "zbad.yaml");
  ExpectError("hrc_eval --profiles " + dir + "/fast.yaml", "not a folder");
  ExpectError("hrc_eval --profiles " + dir + " --csv x.csv", "--profiles prints one table");
  ExpectError("hrc_eval --profiles " + dir + " --baseline tests/regression/baseline.yaml",
              "drop --profiles");
  ExpectError("hrc_frontier --replot /nonexistent.csv",
              "--replot /nonexistent.csv: cannot read frontier CSV (No such file or directory)");
}

TEST(AppsTest, BaselineOptionsAreChecked) {
  ExpectError("hrc_eval --baseline /nonexistent/baseline.yaml",
              "/nonexistent/baseline.yaml: cannot read baseline file");
  ExpectError("hrc_eval --baseline x.yaml --policy greedy",
              "--baseline evaluates the baseline file's own policies; drop --policy");
  ExpectError("hrc_eval --bless", "--bless and --physics-only need --baseline FILE");
}

TEST(AppsTest, ServeRefusesBadInputs) {
  const std::string tracked = std::string(HRC_SOURCE_DIR) + "/docs/runs/tracked";
  ExpectError("hrc_serve", "--policy is required");
  ExpectError("hrc_serve --policy /no/such/run", "--policy '/no/such/run': no such checkpoint");
  ExpectError("hrc_serve --example-track", "--example-track: only in tracked mode");
  ExpectError("hrc_serve --policy " + tracked + " --port 0 --max-sessions 0",
              "--max-sessions: Value 0 not in range 1 to 100000");
  ExpectError("hrc_serve --policy " + tracked + " --port 0 --host 0.0.0.0",
              "binding beyond loopback needs --token-file");
  // a run folder brings its own config (here: tracked); a bare checkpoint file does not, and a
  // tracked-mode one served in oracle mode is refused with both layouts named
  Outcome o = RunApp("hrc_serve --policy " + tracked + " --print-config");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("config: " + tracked + "/config.yaml (the run's"), std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("mode: tracked"), std::string::npos) << o.output;
  o = RunApp("hrc_serve --policy " + tracked + "/checkpoint.pt --port 0");
  EXPECT_NE(o.status, 0);
  EXPECT_NE(o.output.find("set perception.mode=tracked"), std::string::npos) << o.output;
  // the examples are one line of JSON each; the tracked act request names its session
  o = RunApp("hrc_serve --set perception.mode=tracked --example-request");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("\"session\":\"cell-1\""), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("measured_position"), std::string::npos) << o.output;
  o = RunApp("hrc_serve --set perception.mode=tracked --example-track");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("\"start\""), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("\"arrived\""), std::string::npos) << o.output;
}

TEST(AppsTest, SeedModePrintsItsLayoutAndAnExampleRequest) {
  // the thesis's observation: the human's position, velocity and target zone, no task
  Outcome o = RunApp("hrc_eval --obs-table --set perception.mode=seed");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("Observation layout 'seed' (perception.mode), 55 floats"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("`target_zone`"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("`activity`"), std::string::npos) << o.output;
  o = RunApp("hrc_serve --set perception.mode=seed --example-request");
  EXPECT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("\"target_zone\""), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("\"activity\""), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("\"task_time_left\""), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("\"session\""), std::string::npos) << o.output;
  ExpectError("hrc_serve --set perception.mode=seed --example-track",
              "--example-track: only in tracked mode");
}

// the port hrc_serve announces on stderr in `log` (0 until it has)
int AnnouncedPort(const std::string& log) {
  const std::string text = hrc_test::Slurp(log);
  const size_t at = text.find("http://127.0.0.1:");
  return at == std::string::npos ? 0 : std::atoi(text.c_str() + at + 17);
}

TEST(AppsTest, ServeStopsPromptlyWhileAControllerStaysConnected) {
  const std::string log = testing::TempDir() + "/serve_stop.log";
  std::remove(log.c_str());
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen(log.c_str(), "w", stderr);
    const std::string app = std::string(HRC_BINARY_DIR) + "/hrc_serve";
    const std::string policy = std::string(HRC_SOURCE_DIR) + "/docs/runs/proactive";
    execl(app.c_str(), app.c_str(), "--policy", policy.c_str(), "--port", "0", nullptr);
    _exit(127);
  }
  int port = 0;
  for (int i = 0; i < 300 && !port; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    port = AnnouncedPort(log);
  }
  ASSERT_GT(port, 0) << hrc_test::Slurp(log);
  // a controller that asks once and keeps its connection open
  const int sock = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(connect(sock, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  const std::string request = "GET /v1/health HTTP/1.1\r\nHost: localhost\r\n\r\n";
  ASSERT_EQ(send(sock, request.data(), request.size(), 0), ssize_t(request.size()));
  char reply[512];
  EXPECT_GT(recv(sock, reply, sizeof(reply), 0), 0);
  EXPECT_EQ(std::string(reply, 12), "HTTP/1.1 200");
  // SIGTERM ends it within the grace period, not the keep-alive timeout (60 s)
  const auto t0 = std::chrono::steady_clock::now();
  kill(pid, SIGTERM);
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(50)) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      ADD_FAILURE() << "hrc_serve still running 50 s after SIGTERM";
      break;
    }
  }
  close(sock);
  // the keep-alive timeout (60 s) is what a server that waited for the client would take
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(30));
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << hrc_test::Slurp(log);
}

TEST(AppsTest, CommissionWritesTheTableTheSpeedSsmReads) {
  const std::string csv = testing::TempDir() + "/stopping.csv";
  const std::string md = testing::TempDir() + "/stopping.md";
  Outcome o =
      RunApp("hrc_commission --set process.crate_mass=4 --speeds 100 --csv " + csv + " --md " + md);
  ASSERT_EQ(o.status, 0) << o.output;
  EXPECT_NE(o.output.find("| crate | 4 | long | shoulder_lift | 100% |"), std::string::npos)
      << o.output;
  EXPECT_TRUE(std::ifstream(md).good());
  // the table drives the speed-dependent SSM of a config with the same masses
  o = RunApp(
      "hrc_eval --policy greedy --episodes 1 --set env.time_limit_min=2 --set "
      "ssm.model=iso15066_speed --set process.crate_mass=4 --set ssm.stopping_table=" +
      csv);
  EXPECT_EQ(o.status, 0) << o.output;
  // and refuses one with other masses, naming the key
  ExpectError(
      "hrc_eval --policy greedy --episodes 1 --set ssm.model=iso15066_speed "
      "--set ssm.stopping_table=" +
          csv,
      csv +
          ": payload crate was measured at 4 kg, but process.crate_mass is 0; "
          "re-measure (hrc_commission) or set process.crate_mass=4");
  ExpectError("hrc_eval --set ssm.stopping_table=" + csv,
              "config: key 'ssm.stopping_table' is set ('" + csv +
                  "') but ssm.model is not iso15066_speed");
  ExpectError(
      "hrc_eval --policy greedy --episodes 1 --set ssm.model=iso15066_speed --set "
      "ssm.stopping_table=/nonexistent/table.csv",
      "ssm.stopping_table: ");
  ExpectError("hrc_commission --speeds 0", "--speeds");
  ExpectError("hrc_commission --rest-mm 1000", "--rest-mm");
}

TEST(AppsTest, HelpWorks) {
  for (const char* app : {"hrc_eval", "hrc_bench", "hrc_train", "hrc_render", "hrc_sweep",
                          "hrc_serve", "hrc_commission"}) {
    Outcome o = RunApp(std::string(app) + " --help");
    EXPECT_EQ(o.status, 0) << app;
    EXPECT_NE(o.output.find("--config"), std::string::npos) << app;
    EXPECT_NE(o.output.find("--set"), std::string::npos) << app;
  }
}

}  // namespace
