// The harness's long-running commands end to end: sharded evaluation and its merge, render
// interrupted and resumed, and bad scenarios through the command line.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <fcntl.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "reports/csv.h"
#include "reports/evaluation.h"
#include "tests/support/bad_scenarios.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

extern char** environ;

namespace cylpose {
namespace {
namespace fs = std::filesystem;
using testing::CommandResult;
using testing::Cylpose;
using ::testing::HasSubstr;
using testing::ReadCsv;
using testing::TestDir;
using testing::WithoutMs;

const std::string kSmoke = std::string(CYLPOSE_SOURCE_DIR) + "/scenarios/smoke.yaml";

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// Every regular file under `dir`, by relative path.
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) out[fs::relative(entry.path(), dir).string()] = ReadFile(entry);
  }
  return out;
}

// summary.json without the timing figures (they differ run to run).
nlohmann::json WithoutTiming(nlohmann::json j) {
  for (auto& [name, m] : j["methods"].items()) {
    m.erase("frames_per_second");
    m.erase("ms_per_frame_median");
  }
  for (auto& g : j["gates"]) {
    if (g["metric"] == "frames_per_second" || g["metric"] == "ms_per_frame_median") {
      g.erase("value");
      g.erase("passed");
    }
  }
  return j;
}

TEST(CliEvaluate, ShardsMergeIntoTheUnshardedEvaluation) {
  const fs::path dir = TestDir();
  CommandResult whole =
      Cylpose("evaluate " + kSmoke + " --frames 6 --out " + (dir / "whole").string(), dir);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  // Four shards of six frames: 2, 2, 1 and 1 frames.
  std::string shards;
  for (int i = 0; i < 4; ++i) {
    const fs::path out = dir / ("shard" + std::to_string(i));
    const CommandResult r = Cylpose("evaluate " + kSmoke + " --frames 6 --shard " +
                                        std::to_string(i) + "/4 --out " + out.string(),
                                    dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(ReadFile(out / "summary.json"));
    EXPECT_EQ(j["frames"], i < 2 ? 2 : 1);
    EXPECT_EQ(j["shard"]["index"], i);
    EXPECT_EQ(j["shard"]["count"], 4);
    shards += " " + out.string();
  }
  const CommandResult merge =
      Cylpose("merge" + shards + " --out " + (dir / "merged").string(), dir);
  ASSERT_EQ(merge.exit_code, 0) << merge.err;
  const nlohmann::json a = nlohmann::json::parse(ReadFile(dir / "whole/summary.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadFile(dir / "merged/summary.json"));
  EXPECT_FALSE(b.contains("shard"));
  // Exactly equal, not approximately: both summaries are computed from the rows as errors.csv
  // holds them.
  EXPECT_EQ(WithoutTiming(a), WithoutTiming(b));
  EXPECT_EQ(WithoutMs(ReadCsv(dir / "whole/errors.csv")),
            WithoutMs(ReadCsv(dir / "merged/errors.csv")));
  EXPECT_EQ(ReadFile(dir / "whole/overlay.png"), ReadFile(dir / "merged/overlay.png"));
  for (const char* png : {"error_vs_q1.png", "error_histogram.png", "error_vs_link2_points.png"}) {
    EXPECT_TRUE(fs::exists(dir / "merged" / png)) << png;
  }

  // A shard missing, or given twice, is refused.
  CommandResult bad = Cylpose("merge " + (dir / "shard0").string() + " " +
                                  (dir / "shard1").string() + " --out " + (dir / "m2").string(),
                              dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("shard 2/4 missing"));
  bad = Cylpose(
      "merge" + shards + " " + (dir / "shard0").string() + " --out " + (dir / "m3").string(), dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("shard 0 given twice"));
  // A shard of another run (the same scenario with a miscalibrated rig) is refused, naming what
  // differs, and nothing is written.
  std::ofstream(dir / "smoke.yaml")
      << "include: " << kSmoke << "\ncalibration_error: {rotation_deg: 1}\n";
  const CommandResult other =
      Cylpose("evaluate " + (dir / "smoke.yaml").string() + " --frames 6 --shard 1/4 --out " +
                  (dir / "other1").string(),
              dir);
  // Exit 1: model_fit's gates fail on a miscalibrated rig; the shard is written all the same.
  ASSERT_TRUE(fs::exists(dir / "other1/summary.json")) << other.err;
  bad = Cylpose("merge " + (dir / "shard0").string() + " " + (dir / "other1").string() + " " +
                    (dir / "shard2").string() + " " + (dir / "shard3").string() + " --out " +
                    (dir / "m5").string(),
                dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("other1/summary.json: run.calibration_error.rotation_deg: another "
                                 "run than the first shard's: 1.0 here, 0.0 in"));
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "m5"));
  bad = Cylpose("evaluate " + kSmoke + " --shard 4/4 --out " + (dir / "m4").string(), dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--shard: '4/4' is not i/N with 0 <= i < N"));
  EXPECT_FALSE(fs::exists(dir / "m4"));
}

// Determinism: the thread count changes only the speed. render writes the same bytes; evaluate
// the same rows, summary, overlay and plots (its workers take frames in any order; the rows are
// joined in frame order).
TEST(CliDeterminism, OneTwoAndFourThreadsGiveTheSameOutputs) {
  const fs::path dir = TestDir();
  for (const char* threads : {"1", "2", "4"}) {
    const std::string t = threads;
    CommandResult r = Cylpose("render " + kSmoke + " --frames 3 --threads " + t + " --out " +
                                  (dir / ("render" + t)).string(),
                              dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = Cylpose("evaluate " + kSmoke + " --frames 6 --threads " + t + " --out " +
                    (dir / ("evaluate" + t)).string(),
                dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const std::string t : {"2", "4"}) {
    EXPECT_TRUE(Files(dir / "render1") == Files(dir / ("render" + t))) << t << " threads";
    EXPECT_EQ(
        WithoutTiming(nlohmann::json::parse(ReadFile(dir / "evaluate1/summary.json"))),
        WithoutTiming(nlohmann::json::parse(ReadFile(dir / ("evaluate" + t) / "summary.json"))))
        << t << " threads";
    EXPECT_EQ(WithoutMs(ReadCsv(dir / "evaluate1/errors.csv")),
              WithoutMs(ReadCsv(dir / ("evaluate" + t) / "errors.csv")))
        << t << " threads";
    // Every PNG (the plots are drawn by as many gnuplots as threads, each a part of them).
    std::vector<std::string> pngs;
    for (const auto& e : fs::directory_iterator(dir / "evaluate1")) {
      if (e.path().extension() == ".png") pngs.push_back(e.path().filename().string());
    }
    for (const char* file :
         {"overlay.png", "error_vs_q1.png", "error_histogram.png", "error_vs_link2_points.png"}) {
      EXPECT_NE(std::find(pngs.begin(), pngs.end(), file), pngs.end()) << file;
    }
    for (const std::string& file : pngs) {
      EXPECT_EQ(ReadFile(dir / "evaluate1" / file), ReadFile(dir / ("evaluate" + t) / file))
          << file << ", " << t << " threads";
    }
    EXPECT_FALSE(fs::exists(dir / ("evaluate" + t) / "plots.0.gp.tmp"));
  }
}

// Starts build/cylpose with `args` in the background; stderr goes to `err`.
pid_t Start(const std::vector<std::string>& args, const fs::path& err) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all = {CYLPOSE_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, CYLPOSE_BINARY, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// Waits (up to a minute) until `path` exists or the process has ended.
void WaitFor(const fs::path& path, pid_t pid) {
  for (int i = 0; i < 6000 && !fs::exists(path); ++i) {
    if (waitpid(pid, nullptr, WNOHANG) != 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

int ExitCode(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CliRender, InterruptedAndResumedGivesTheSameBytesAsOneRun) {
  const fs::path dir = TestDir();
  const std::string frames = "10";
  CommandResult one =
      Cylpose("render " + kSmoke + " --frames " + frames + " --out " + (dir / "one").string(), dir);
  ASSERT_EQ(one.exit_code, 0) << one.err;

  // SIGINT: the frame in hand is finished, the command says so and exits with 128 + 2.
  const fs::path part = dir / "part";
  pid_t pid =
      Start({"render", kSmoke, "--frames", frames, "--threads", "1", "--out", part.string()},
            dir / "err.txt");
  WaitFor(part / "frames/000001", pid);
  kill(pid, SIGINT);
  ASSERT_EQ(ExitCode(pid), 130) << ReadFile(dir / "err.txt");
  EXPECT_THAT(ReadFile(dir / "err.txt"), HasSubstr("render again with --resume to finish"));
  // Only whole frames: every folder has all 8 files and a frames.csv row, nothing temporary.
  int folders = 0;
  for (const auto& entry : fs::directory_iterator(part / "frames")) {
    EXPECT_EQ(entry.path().extension(), "") << entry.path();
    EXPECT_EQ(std::distance(fs::directory_iterator(entry), fs::directory_iterator()), 8);
    ++folders;
  }
  EXPECT_GE(folders, 2);
  EXPECT_LT(folders, 10);
  EXPECT_EQ(ReadCsv(part / "frames.csv").size(), 1u + folders);

  // Without --resume an existing dataset is not overwritten.
  CommandResult again =
      Cylpose("render " + kSmoke + " --frames " + frames + " --out " + part.string(), dir);
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_THAT(again.err, HasSubstr("already holds a dataset; --resume completes it"));

  // SIGKILL in the middle of a resumed run: whatever it leaves, the next resume cleans up.
  pid = Start(
      {"render", kSmoke, "--frames", frames, "--threads", "1", "--resume", "--out", part.string()},
      dir / "err.txt");
  WaitFor(part / "frames" / ("00000" + std::to_string(folders + 1)), pid);
  kill(pid, SIGKILL);
  ExitCode(pid);
  const CommandResult resume =
      Cylpose("render " + kSmoke + " --frames " + frames + " --resume --out " + part.string(), dir);
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  // Every draw depends on (seed, frame, camera, pixel) only: the pieces add up to one run.
  const auto expected = Files(dir / "one"), actual = Files(part);
  ASSERT_EQ(expected.size(), actual.size());
  for (const auto& [name, bytes] : expected) {
    ASSERT_TRUE(actual.count(name)) << name;
    EXPECT_TRUE(actual.at(name) == bytes) << name << " differs";
  }
}

// Lines in a file (0 when it does not exist).
int LineCount(const fs::path& path) {
  const std::string text = ReadFile(path);
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// Waits (up to a minute) until `path` has at least `lines` lines or the process has ended.
void WaitForLines(const fs::path& path, int lines, pid_t pid) {
  for (int i = 0; i < 6000 && LineCount(path) < lines; ++i) {
    if (waitpid(pid, nullptr, WNOHANG) != 0) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

TEST(CliEvaluate, InterruptedAndResumedGivesTheUninterruptedEvaluation) {
  const fs::path dir = TestDir();
  const std::string frames = "10";
  CommandResult one = Cylpose(
      "evaluate " + kSmoke + " --frames " + frames + " --out " + (dir / "one").string(), dir);
  ASSERT_EQ(one.exit_code, 0) << one.err;

  // SIGTERM after two frames (a header and 2 x 2 rows in the journal): exit 128 + 15, the
  // finished frames kept, no evaluation written.
  const fs::path part = dir / "part";
  const fs::path journal = part / ".resume/errors.csv";
  pid_t pid =
      Start({"evaluate", kSmoke, "--frames", frames, "--threads", "1", "--out", part.string()},
            dir / "err.txt");
  WaitForLines(journal, 5, pid);
  kill(pid, SIGTERM);
  ASSERT_EQ(ExitCode(pid), 143) << ReadFile(dir / "err.txt");
  EXPECT_THAT(ReadFile(dir / "err.txt"), HasSubstr("evaluate again with --resume to finish"));
  EXPECT_FALSE(fs::exists(part / "summary.json"));
  EXPECT_FALSE(fs::exists(part / "errors.csv"));
  const int kept = LineCount(journal);
  EXPECT_GE(kept, 5);
  EXPECT_LT(kept, 21);

  // Resuming into the folder of another run is refused with one line naming what differs, and
  // nothing in the folder changes (the case: the scenario gains a calibration error;
  // the fingerprint used to cover the methods only, and mixed the two worlds).
  const auto before = Files(part);
  fs::create_directories(dir / "changed");
  std::ofstream(dir / "changed/smoke.yaml")
      << "include: " << kSmoke << "\ncalibration_error: {rotation_deg: 5, translation_m: 0.05}\n";
  for (const auto& [args, differs] : std::vector<std::pair<std::string, std::string>>{
           {(dir / "changed/smoke.yaml").string(),
            "its calibration_error.rotation_deg is 0.0, this run's 5.0"},
           {kSmoke + " --methods proposed",
            "its methods[0] is \"original\", this run's \"proposed\""},
           {kSmoke + " --impl pcl_reference",
            "its implementation is \"fast\", this run's \"pcl_reference\""}}) {
    const CommandResult other = Cylpose(
        "evaluate " + args + " --frames " + frames + " --resume --out " + part.string(), dir);
    EXPECT_EQ(other.exit_code, 2) << args;
    EXPECT_THAT(other.err,
                HasSubstr(".resume/run.json: an unfinished evaluation of another run (" + differs))
        << args;
    EXPECT_EQ(std::count(other.err.begin(), other.err.end(), '\n'), 1) << other.err;
    EXPECT_TRUE(Files(part) == before) << args;
  }

  // SIGKILL in a resumed run, then a cut last line (as a kill in mid-write leaves it): the next
  // resume drops what is not whole and finishes.
  pid = Start({"evaluate", kSmoke, "--frames", frames, "--threads", "1", "--resume", "--out",
               part.string()},
              dir / "err.txt");
  WaitForLines(journal, kept + 2, pid);
  kill(pid, SIGKILL);
  ExitCode(pid);
  std::ofstream(journal, std::ios::app) << "9,proposed,12.5";
  const auto journalled = ReadCsv(journal);  // its frame 0 rows, timing and all
  const CommandResult resume = Cylpose(
      "evaluate " + kSmoke + " --frames " + frames + " --resume --out " + part.string(), dir);
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_FALSE(fs::exists(part / ".resume"));
  EXPECT_EQ(WithoutTiming(nlohmann::json::parse(ReadFile(dir / "one/summary.json"))),
            WithoutTiming(nlohmann::json::parse(ReadFile(part / "summary.json"))));
  EXPECT_EQ(WithoutMs(ReadCsv(dir / "one/errors.csv")), WithoutMs(ReadCsv(part / "errors.csv")));
  EXPECT_EQ(ReadFile(dir / "one/overlay.png"), ReadFile(part / "overlay.png"));
  // Finished frames are not evaluated again: frame 0's rows keep the journal's times (a new
  // estimate would time differently).
  EXPECT_EQ(ReadCsv(part / "errors.csv")[1], journalled[1]);
  EXPECT_EQ(ReadCsv(part / "errors.csv")[2], journalled[2]);
}

// The overlay is drawn from the frame as the workers rendered it, or, when that frame was
// finished before a resume, from the frame rendered and estimated again: the same bytes either
// way. Here the journal holds the overlay's frame (its rows copied from the whole run).
TEST(CliEvaluate, ResumedWithTheOverlaysFrameFinishedDrawsTheSameOverlay) {
  const fs::path dir = TestDir();
  const std::string frames = "10";
  const CommandResult one = Cylpose(
      "evaluate " + kSmoke + " --frames " + frames + " --out " + (dir / "one").string(), dir);
  ASSERT_EQ(one.exit_code, 0) << one.err;
  // The overlay's frame, as evaluate chooses it (the fewest link 2 points).
  const int overlay = reports::OverlayFrame(reports::ReadErrors(dir / "one/errors.csv"));
  ASSERT_GE(overlay, 0);
  const std::string overlay_frame = std::to_string(overlay);

  const fs::path part = dir / "part";
  const fs::path journal = part / ".resume/errors.csv";
  const pid_t pid =
      Start({"evaluate", kSmoke, "--frames", frames, "--threads", "1", "--out", part.string()},
            dir / "err.txt");
  WaitForLines(journal, 3, pid);
  kill(pid, SIGTERM);
  ASSERT_EQ(ExitCode(pid), 143) << ReadFile(dir / "err.txt");
  bool journalled = false;
  for (const auto& row : ReadCsv(journal)) journalled |= row[0] == overlay_frame;
  if (!journalled) {  // its rows as the whole run wrote them, appended as a worker appends them
    std::ifstream whole(dir / "one/errors.csv");
    std::ofstream out(journal, std::ios::app);
    for (std::string line; std::getline(whole, line);) {
      if (line.substr(0, line.find(',')) == overlay_frame) out << line << "\n";
    }
  }
  const CommandResult resume = Cylpose(
      "evaluate " + kSmoke + " --frames " + frames + " --resume --out " + part.string(), dir);
  ASSERT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_EQ(WithoutMs(ReadCsv(dir / "one/errors.csv")), WithoutMs(ReadCsv(part / "errors.csv")));
  EXPECT_EQ(ReadFile(dir / "one/overlay.png"), ReadFile(part / "overlay.png"));
}

TEST(CliEvaluate, EveryBadScenarioExitsTwoWithOneLineNamingIt) {
  const fs::path dir = TestDir();
  for (const testing::BadScenario& c : testing::BadScenarios()) {
    std::ofstream(dir / "s.yaml") << c.yaml;
    const CommandResult r =
        Cylpose("evaluate " + (dir / "s.yaml").string() + " --out " + (dir / "out").string(), dir);
    EXPECT_EQ(r.exit_code, 2) << c.yaml;
    EXPECT_THAT(r.err, HasSubstr(c.message)) << c.yaml;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << c.yaml;
  }
}

// DESIGN.md section 5: --version on the binary (exit 0), --help on each subcommand.
TEST(Cli, PrintsItsVersionAndEachSubcommandsHelp) {
  const fs::path dir = TestDir();
  const std::string out = (dir / "out.txt").string();
  CommandResult r = Cylpose("--version > " + out, dir);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(ReadFile(out).rfind("cylpose ", 0), 0u) << ReadFile(out);
  for (const char* sub : {"render", "estimate", "score", "evaluate", "merge", "reproduce",
                          "calibrate", "bench-compare"}) {
    r = Cylpose(std::string(sub) + " --help > " + out, dir);
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_THAT(ReadFile(out), HasSubstr("Usage:")) << sub;
  }
  EXPECT_EQ(Cylpose("no_such_command", dir).exit_code, 2);
}

// PCL's libraries of pcl_reference's stages come with its module alone
// (estimator/internal/pcl_module.h): a process that does not run that implementation maps none
// of them (linked, they cost each process about 60 ms of relocation before main), and one that
// cannot open the module says where it looked in one line, exit 2, before it writes anything.
TEST(Cli, MapsPclsLibrariesOnlyForThePclReference) {
  const fs::path dir = TestDir();
  const std::string out = (dir / "out.txt").string();
  setenv("LD_DEBUG", "files", 1);  // the dynamic loader lists every library it maps on stderr
  CommandResult r = Cylpose("--version > " + out, dir);
  unsetenv("LD_DEBUG");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("libembree3"));  // the list is there
  // None of the module's libraries (pcl_common, PointCloud's few compiled helpers, may come
  // with the simulator: the sanitizer builds link it).
  for (const char* library : {"libpcl_features", "libpcl_filters", "libpcl_segmentation",
                              "libpcl_sample_consensus", "libpcl_search", "libpcl_kdtree"}) {
    EXPECT_THAT(r.err, ::testing::Not(HasSubstr(library)));
  }

  const fs::path evaluation = dir / "evaluation";
  setenv("CYLPOSE_PCL_MODULE", "/nonexistent/libcylpose_pcl_stages.so", 1);
  r = Cylpose(
      "evaluate " + kSmoke + " --impl pcl_reference --frames 1 --out " + evaluation.string(), dir);
  unsetenv("CYLPOSE_PCL_MODULE");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/libcylpose_pcl_stages.so"));
  EXPECT_THAT(r.err, HasSubstr("CYLPOSE_PCL_MODULE"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(evaluation));
}

}  // namespace
}  // namespace cylpose
