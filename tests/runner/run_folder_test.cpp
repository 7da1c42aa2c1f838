// The run folder a person finds their way in (runner/README.md, "The run
// folder"): index.json, runner status --jobs and its exit code, interrupted
// told from failed, the folder's lock, the overall ETA, compare, recover,
// --version and help, runner sim from another working directory and its
// picture's legend. Runs the real `runner` binary on the machinery manifest;
// the CiRun tests read the ci manifest's run (tests/ci).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "backend_common.h"
#include "engine/graph.h"
#include "engine/manifest.h"
#include "logs/mcap.h"
#include "pipeline/pipeline.h"
#include "runner_process.h"

namespace fs = std::filesystem;
using nlohmann::json;
using runner_test::artifact_of;
using runner_test::Result;
using runner_test::run;

namespace {

const fs::path kRunner = PERNAV_RUNNER_EXE;
const fs::path kManifest = PERNAV_TEST_MANIFEST;

fs::path fresh_dir(const std::string& name) { return runner_test::fresh_dir("pernav_run_folder", name); }

json read_json(const fs::path& file) { return json::parse(runner::read_file(file)); }

std::string manifest_args(const fs::path& dir, const std::string& extra = "") {
  return kManifest.string() + " --out " + dir.string() + (extra.empty() ? "" : " " + extra);
}

// The line of `runner status --jobs` output that starts with the job's name.
std::string job_line(const std::string& output, const std::string& job) {
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(job + " ", 0) == 0) return line;
  }
  return "";
}

// Starts `runner ARGS...` as a child process (stdout and stderr to `log`).
pid_t start_runner(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::freopen(log.c_str(), "w", stdout);
    ::dup2(::fileno(stdout), STDERR_FILENO);
    std::vector<std::string> all = {kRunner.string()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(kRunner.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// Polls the run index until `job` is running: the runner writes that state
// before it waits for the job, so the condition, not a delay, synchronises.
bool wait_until_running(const fs::path& run_dir, const std::string& job, pid_t runner) {
  for (int i = 0; i < 60000; ++i) {  // at most ten minutes on a loaded machine
    int status = 0;
    if (::waitpid(runner, &status, WNOHANG) == runner) return false;  // it ended first
    try {
      const json index = read_json(run_dir / "index.json");
      if (index.at("jobs").at(job).at("state") == "running") return true;
    } catch (const std::exception&) {
      // not written yet
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace

TEST(RunFolder, IndexAndStatusJobsAfterARun) {
  const fs::path dir = fresh_dir("index");
  ASSERT_EQ(run("run " + manifest_args(dir, "--quiet")).exit_code, 0);
  const runner::Graph g = runner::plan(runner::load_manifest(kManifest));
  const json index = read_json(dir / "index.json");
  ASSERT_EQ(index.at("jobs").size(), g.jobs().size());
  const Result status = run("status " + manifest_args(dir, "--jobs"));
  EXPECT_EQ(status.exit_code, 0) << status.output;
  for (const runner::Job& job : g.jobs()) {
    const json& j = index.at("jobs").at(job.name);
    EXPECT_EQ(j.at("key"), job.key);
    EXPECT_EQ(j.at("stage"), job.stage);
    EXPECT_EQ(j.at("state"), "done");
    EXPECT_GT(j.at("wall_s").get<double>(), 0.0);
    const std::string artifact = "artifacts/" + job.stage + "/" + job.key.substr(0, 16);
    EXPECT_EQ(j.at("artifact"), artifact);
    EXPECT_EQ(read_json(dir / artifact / "meta.json").at("wall_s"), j.at("wall_s"));
    const std::string line = job_line(status.output, job.name);
    EXPECT_TRUE(std::regex_search(line, std::regex(" " + job.stage + " +done +[0-9.]+ s +" + job.key.substr(0, 16) +
                                                   " +" + artifact + "$")))
        << line << "\n" << status.output;
  }
  // A rerun records every job as reused.
  ASSERT_EQ(run("run " + manifest_args(dir, "--quiet")).exit_code, 0);
  for (const auto& [name, j] : read_json(dir / "index.json").at("jobs").items()) EXPECT_EQ(j.at("state"), "reused");
  fs::remove_all(dir);
}

TEST(RunFolder, StatusFailsOnADamagedArtifact) {
  const fs::path dir = fresh_dir("damaged");
  ASSERT_EQ(run("run " + manifest_args(dir, "--quiet")).exit_code, 0);
  const fs::path data = artifact_of(dir, "sim", "dataset.bin");
  ASSERT_FALSE(data.empty());
  {
    std::fstream f(data, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  }
  const Result status = run("status " + manifest_args(dir, "--jobs"));
  EXPECT_EQ(status.exit_code, 1) << status.output;
  EXPECT_NE(status.output.find(" damaged "), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("dataset.bin does not match its hash"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("0 failed, 1 damaged"), std::string::npos) << status.output;
  fs::remove_all(dir);
}

TEST(RunFolder, StatusFailsOnAFailedJobAndNamesIt) {
  const fs::path dir = fresh_dir("failed");
  // One dataset frame per episode is too few for the VAE.
  const std::string args = manifest_args(dir, "--set sim.dataset_every=1000");
  ASSERT_EQ(run("run " + args + " --quiet").exit_code, 1);
  EXPECT_EQ(read_json(dir / "index.json").at("jobs").at("vae/fov87.0").at("state"), "failed");
  const Result status = run("status " + args + " --jobs");
  EXPECT_EQ(status.exit_code, 1) << status.output;
  EXPECT_TRUE(std::regex_search(job_line(status.output, "vae/fov87.0"), std::regex(" vae +failed "))) << status.output;
  EXPECT_NE(status.output.find("exit code 1; log: "), std::string::npos) << status.output;
  EXPECT_EQ(status.output.find("interrupted:"), std::string::npos) << status.output;
  const Result counts = run("status " + args);
  EXPECT_EQ(counts.exit_code, 1) << counts.output;
  EXPECT_NE(counts.output.find("vae                 0        0        1        0            0"), std::string::npos)
      << counts.output;
  fs::remove_all(dir);
}

// A VAE job that would train for hours is running when its runner gets kill -9:
// meanwhile a second runner is refused naming the first; afterwards status
// calls the job interrupted, not failed, and the next runner takes the lock over.
TEST(RunFolder, LockRefusesASecondRunnerAndKillNineLeavesAnInterruptedJob) {
  const fs::path dir = fresh_dir("interrupted");
  const std::vector<std::string> long_run = {"run", kManifest.string(), "--out", dir.string(), "--quiet",
                                             "--set", "vae.steps=10000000"};
  const pid_t first = start_runner(long_run, dir.string() + ".first.log");
  ASSERT_TRUE(wait_until_running(dir, "vae/fov87.0", first)) << runner::read_file(dir.string() + ".first.log");

  const std::string args = manifest_args(dir, "--set vae.steps=10000000");
  const Result running = run("status " + args + " --jobs");
  EXPECT_EQ(running.exit_code, 0) << running.output;
  EXPECT_TRUE(std::regex_search(job_line(running.output, "vae/fov87.0"), std::regex(" vae +running "))) << running.output;
  EXPECT_NE(running.output.find("runner process " + std::to_string(first) + " is working on this folder"),
            std::string::npos) << running.output;
  const Result second = run("run " + args);
  EXPECT_EQ(second.exit_code, 4) << second.output;
  EXPECT_NE(second.output.find("is in use by another runner: process " + std::to_string(first)), std::string::npos)
      << second.output;
  EXPECT_EQ(read_json(dir / "index.json").at("runner_pid"), first);  // the refused runner wrote nothing
  // tune writes its evaluations' jobs here too; a search that passes its checks is refused at the lock.
  const fs::path demo = kManifest.parent_path() / "../../../experiments/demo.toml";
  const Result tune = run("tune " + demo.string() + " --out " + dir.string() +
                          " --set tune.parameters.lambda_bc.lower=0.5 --set tune.parameters.lambda_bc.upper=10"
                          " --set 'tune.validation=[\"armchair_encounter\"]'");
  EXPECT_EQ(tune.exit_code, 4) << tune.output;
  EXPECT_NE(tune.output.find("is in use by another runner: process " + std::to_string(first)), std::string::npos)
      << tune.output;

  ::kill(first, SIGKILL);
  int wstatus = 0;
  ASSERT_EQ(::waitpid(first, &wstatus, 0), first);
  const Result after = run("status " + args + " --jobs");
  EXPECT_EQ(after.exit_code, 1) << after.output;
  EXPECT_TRUE(std::regex_search(job_line(after.output, "vae/fov87.0"), std::regex(" vae +interrupted "))) << after.output;
  EXPECT_NE(after.output.find("1 jobs interrupted"), std::string::npos) << after.output;
  EXPECT_EQ(after.output.find("failed"), std::string::npos) << after.output;
  EXPECT_EQ(after.output.find("is working on this folder"), std::string::npos) << after.output;

  // The lock file still names the killed runner; the next one takes it over and finishes.
  EXPECT_EQ(read_json(dir / "runner.lock").at("pid"), first);
  const Result resumed = run("run " + manifest_args(dir, "--plain"));
  EXPECT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("runner process " + std::to_string(first) + " died holding it"), std::string::npos)
      << resumed.output;
  EXPECT_NE(resumed.output.find("1 jobs ran, 2 reused"), std::string::npos) << resumed.output;
  // Released on purpose: the next runner reports no takeover.
  const Result again = run("run " + manifest_args(dir, "--plain"));
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(again.output.find("died holding it"), std::string::npos) << again.output;
  fs::remove_all(dir);
  fs::remove(dir.string() + ".first.log");
}

// A tune whose manifest has an error is refused before it creates or locks
// its run folder.
TEST(RunFolder, TuneWithABadManifestLeavesNoRunFolder) {
  const fs::path dir = fresh_dir("tune_bad");
  fs::remove_all(dir);
  const Result bad = run("tune " + manifest_args(dir, "--set vae.stpes=5"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("vae.stpes"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir)) << "tune created " << dir << " for a manifest it refused";
}

TEST(RunFolder, OverallEtaFromTheStagesMeasuredRates) {
  std::map<std::string, runner::StageTimes> stages;
  stages["sim"] = {3, {2.0, 4.0}};  // mean 3 s, 3 to go
  stages["vae"] = {1, {}};          // none finished: not measured
  const std::vector<runner::RunningTime> running = {{"sim", 1.0, -1.0}, {"sim", 0.5, 7.0}};
  const runner::OverallEta eta = runner::overall_eta(stages, running, 2);
  // 3 x 3 s + (3 - 1) s + its own 7 s = 18 job-seconds on 2 slots.
  EXPECT_DOUBLE_EQ(eta.seconds, 9.0);
  EXPECT_EQ(eta.unmeasured, std::vector<std::string>{"vae"});
  EXPECT_EQ(runner::eta_text(eta), "at least 0:09 left (vae not measured yet)");
  // One job left, 4 slots: as long as that job, not a quarter of it.
  stages.erase("vae");
  EXPECT_DOUBLE_EQ(runner::overall_eta({{"sim", {1, {6.0}}}}, {}, 4).seconds, 6.0);
  EXPECT_EQ(runner::eta_text(runner::overall_eta({{"sim", {1, {6.0}}}}, {}, 4)), "about 0:06 left");
  EXPECT_LT(runner::overall_eta({{"vae", {1, {}}}}, {}, 1).seconds, 0.0);

  // A run reports it: one JSON eta event at least, counting the jobs.
  const fs::path dir = fresh_dir("eta");
  const Result r = run("run " + manifest_args(dir, "--json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::istringstream in(r.output);
  int events = 0;
  for (std::string line; std::getline(in, line);) {
    const json j = json::parse(line, nullptr, false);
    if (!j.is_object() || j.value("event", "") != "eta") continue;
    ++events;
    EXPECT_EQ(j.at("total"), 3);
    EXPECT_TRUE(j.contains("eta_s") && j.contains("unmeasured")) << line;
  }
  EXPECT_GE(events, 1) << r.output;
  fs::remove_all(dir);
}

TEST(RunFolder, CompareNamesTheOneArtifactThatDiffers) {
  const fs::path a = fresh_dir("compare_a"), b = fresh_dir("compare_b");
  ASSERT_EQ(run("run " + manifest_args(a, "--quiet")).exit_code, 0);
  ASSERT_EQ(run("run " + manifest_args(b, "--quiet --set vae.lr=0.002")).exit_code, 0);
  const Result same = run("compare " + a.string() + " " + a.string());
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(same.output.find("artifacts: 3 the same, 0 differ, 0 damaged, 0 in one run only"), std::string::npos)
      << same.output;
  const Result r = run("compare " + a.string() + " " + b.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(std::regex_search(r.output, std::regex("differs +vae/fov87.0 +A [0-9a-f]{16}  B [0-9a-f]{16}"))) << r.output;
  EXPECT_NE(r.output.find("artifacts: 2 the same, 1 differ, 0 damaged, 0 in one run only"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("no headline figures"), std::string::npos) << r.output;
  // A damaged artifact is named, not compared.
  const fs::path data = artifact_of(b, "sim", "dataset.bin");
  std::ofstream(data, std::ios::app) << "x";
  const Result damaged = run("compare " + a.string() + " " + b.string());
  EXPECT_EQ(damaged.exit_code, 1) << damaged.output;
  EXPECT_NE(damaged.output.find("dataset.bin does not match its hash"), std::string::npos) << damaged.output;
  EXPECT_EQ(run("compare " + a.string() + " /nonexistent").exit_code, 105) << "CLI11: not a folder";
  fs::remove_all(a);
  fs::remove_all(b);
}

// How many episodes end in what ReadMode::recover finds in a log's first `bytes`.
size_t recovered_episode_ends(const std::string& log, size_t bytes) {
  const logs::ReadResult r =
      logs::Reader(std::vector<uint8_t>(log.begin(), log.begin() + long(bytes)), "cut").read(logs::ReadMode::recover);
  size_t ends = 0;
  for (const logs::Message& m : r.messages) ends += r.channels.at(m.channel_id).topic == "/episode/end";
  return ends;
}

TEST(RunFolder, RecoverWritesTheCompleteChunksOfATruncatedLog) {
  const fs::path dir = fresh_dir("recover");
  ASSERT_EQ(run("run " + manifest_args(dir, "--quiet")).exit_code, 0);
  const runner::Graph g = runner::plan(runner::load_manifest(kManifest));
  const fs::path log = runner::ArtifactStore(dir).dir(g.at("sim/office/mode3")) / "episodes.mcap";
  const std::string bytes = runner::read_file(log);
  // The first cut (in twentieths of the file) after a whole episode and before the last one ends.
  size_t cut_at = 0;
  const size_t episodes = recovered_episode_ends(bytes, bytes.size());
  for (size_t k = 10; k < 20 && !cut_at; ++k) {
    const size_t ends = recovered_episode_ends(bytes, bytes.size() * k / 20);
    if (ends >= 1 && ends < episodes) cut_at = bytes.size() * k / 20;
  }
  ASSERT_GT(cut_at, 0u) << "no cut of " << log << " leaves a whole episode and loses another";
  const fs::path cut = dir / "cut.mcap", fixed = dir / "fixed.mcap";
  std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(cut_at));
  EXPECT_THROW(logs::Reader(cut).read(logs::ReadMode::indexed), logs::McapError);
  // Replay of the unfinished file points at recover.
  const Result unfinished = run("replay " + cut.string() + " --episode 0");
  EXPECT_EQ(unfinished.exit_code, 1) << unfinished.output;
  EXPECT_NE(unfinished.output.find("runner recover " + cut.string() + " --out FIXED.mcap"), std::string::npos)
      << unfinished.output;

  const Result r = run("recover " + cut.string() + " --out " + fixed.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("unfinished"), std::string::npos) << r.output;
  const logs::ReadResult original = logs::Reader(log).read(logs::ReadMode::indexed);
  const logs::ReadResult recovered = logs::Reader(fixed).read(logs::ReadMode::indexed);
  EXPECT_TRUE(recovered.complete);
  ASSERT_GT(recovered.messages.size(), 0u);
  EXPECT_LT(recovered.messages.size(), original.messages.size());
  // What it holds is the original's first messages, byte for byte.
  for (size_t i = 0; i < recovered.messages.size(); ++i) {
    ASSERT_EQ(recovered.messages[i].data, original.messages[i].data) << "message " << i;
    ASSERT_EQ(recovered.messages[i].log_time_ns, original.messages[i].log_time_ns) << "message " << i;
  }
  ASSERT_EQ(recovered.attachments.size(), original.attachments.size());
  // It replays: its first episode is whole; its last one lost its tail.
  const std::string scenes = " --manifest-dir " + kManifest.parent_path().string();
  const Result first = run("replay " + fixed.string() + " --episode 0" + scenes);
  EXPECT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("bit-exact"), std::string::npos) << first.output;
  const Result last = run("replay " + fixed.string() + " --last" + scenes);
  EXPECT_EQ(last.exit_code, 3) << last.output;
  fs::remove_all(dir);
}

TEST(RunFolder, VersionAndHelp) {
  const Result v = run("--version");
  EXPECT_EQ(v.exit_code, 0) << v.output;
  EXPECT_NE(v.output.find("pernav runner 0.1.0"), std::string::npos) << v.output;
  EXPECT_TRUE(std::regex_search(v.output, std::regex("code: +[0-9a-f]{7}"))) << v.output;
  EXPECT_TRUE(std::regex_search(v.output, std::regex("ISA: +-march=x86-64-v3 \\(.*avx2.*\\)"))) << v.output;
  EXPECT_TRUE(std::regex_search(v.output, std::regex("compiler: +GNU 12"))) << v.output;

  const Result help = run("help"), flag = run("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_EQ(help.output, flag.output);
  for (const char* cmd : {"compare", "recover", "status", "help"}) {
    EXPECT_NE(help.output.find("\n  " + std::string(cmd) + " "), std::string::npos) << cmd << "\n" << help.output;
  }
  const Result sim_help = run("help sim");
  EXPECT_EQ(sim_help.exit_code, 0);
  EXPECT_EQ(sim_help.output, run("sim --help").output);
  EXPECT_EQ(run("help status").output, run("status --help").output);
  EXPECT_NE(run("help nosuchcommand").exit_code, 0);
}

TEST(RunFolder, SimFindsTheScenesFromAnotherWorkingDirectoryAndShowsItsDefaults) {
  const fs::path dir = fresh_dir("sim_elsewhere");
  fs::create_directories(dir);
  const std::string cmd = "cd " + dir.string() + " && " + kRunner.string() + " sim --episodes 1 --out out 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  ASSERT_EQ(::pclose(p), 0) << out;
  EXPECT_NE(out.find(std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes/living_room.toml"), std::string::npos) << out;
  const std::string svg = runner::read_file(dir / "out" / "trajectories.svg");

  // The legend, and every label inside the page (by the drawing's own generous width estimate).
  for (const char* name : {">robot<", ">human (static)<", ">human (walk, end)<", ">goal<", ">start<", ">furniture<"}) {
    EXPECT_NE(svg.find(name), std::string::npos) << name;
  }
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("<svg [^>]*width=\"([0-9.]+)\" height=\"([0-9.]+)\"")));
  const double width = std::stod(m[1]), height = std::stod(m[2]);
  const std::regex text("<text x=\"([0-9.-]+)\" y=\"([0-9.-]+)\" font-size=\"([0-9.]+)\"( text-anchor=\"(\\w+)\")?[^>]*>([^<]*)<");
  int labels = 0;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), text); it != std::sregex_iterator(); ++it, ++labels) {
    const double x = std::stod((*it)[1]), y = std::stod((*it)[2]), size = std::stod((*it)[3]);
    const double w = 0.6 * size * double((*it)[6].str().size());
    const std::string anchor = (*it)[5];
    const double left = anchor == "middle" ? x - w / 2 : anchor == "end" ? x - w : x;
    EXPECT_GE(left, 0.0) << (*it)[0];
    EXPECT_LE(left + w, width) << (*it)[0];
    EXPECT_GE(y - size, 0.0) << (*it)[0];
    EXPECT_LE(y, height) << (*it)[0];
  }
  EXPECT_GT(labels, 10);

  const Result help = run("sim --help");
  for (const char* d : {"--scene TEXT=living_room", "=3", "--seed UINT=1", "--hfov FLOAT:FLOAT in [30 - 170]=87", "=out/sim"}) {
    EXPECT_NE(help.output.find(d), std::string::npos) << d << "\n" << help.output;
  }
  fs::remove_all(dir);
}

// The ci manifest's run (tests/ci, fixture ci_run): its index names every
// job with its key, state and artifact; status --jobs says the same; and
// compare of the run with itself shows the headline figures.
TEST(CiRun, IndexStatusAndCompare) {
  const fs::path dir = PERNAV_CI_RUN_DIR;
  const fs::path manifest = fs::path(PERNAV_SOURCE_DIR) / "experiments" / "ci.toml";
  const runner::Graph g = runner::plan(runner::load_manifest(manifest));
  const json index = read_json(dir / "index.json");
  ASSERT_EQ(index.at("jobs").size(), g.jobs().size());
  const Result status = run("status " + manifest.string() + " --out " + dir.string() + " --jobs");
  EXPECT_EQ(status.exit_code, 0) << status.output;
  for (const runner::Job& job : g.jobs()) {
    const json& j = index.at("jobs").at(job.name);
    EXPECT_EQ(j.at("key"), job.key) << job.name;
    EXPECT_TRUE(j.at("state") == "done" || j.at("state") == "reused") << job.name << ": " << j.dump();
    EXPECT_TRUE(fs::exists(dir / j.at("artifact").get<std::string>() / "meta.json")) << job.name;
    EXPECT_NE(job_line(status.output, job.name).find(" done "), std::string::npos) << job.name << "\n" << status.output;
  }
  const Result same = run("compare " + dir.string() + " " + dir.string());
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(same.output.find(std::to_string(g.jobs().size()) + " the same, 0 differ"), std::string::npos) << same.output;
  EXPECT_TRUE(std::regex_search(same.output, std::regex("\nVAE-HA +[0-9]+\\|[0-9]+ +[0-9.]+ \\| [0-9.]+"))) << same.output;
  EXPECT_TRUE(std::regex_search(same.output, std::regex("\n  best_success +\\w+ +\\| \\w+"))) << same.output;
}
