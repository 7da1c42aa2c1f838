// The Slurm backend on the one-node cluster the CTest fixture starts
// (scripts/slurm-start.sh): a manifest gives the same artifacts, byte for
// byte, on the local and the Slurm backend; a rerun submits only what is
// missing; a failing task is named with both its logs; an interrupted runner
// cancels its arrays, or leaves them when told, and a second run adopts them.
#include "slurm_helpers.h"

namespace {

using namespace slurm_test;

const fs::path kManifest = PERNAV_SLURM_MANIFEST;
const fs::path kFailing = PERNAV_FAILING_MANIFEST;
const std::string kSlurm = " --backend slurm --slurm-poll 0.3 ";

class Slurm : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ::setenv("SLURM_CONF", PERNAV_SLURM_CONF, 0); }
};

TEST_F(Slurm, SameArtifactsAsLocalAndARerunSubmitsOnlyWhatIsMissing) {
  const fs::path local = fresh_dir("local"), slurm = fresh_dir("slurm");
  auto t0 = std::chrono::steady_clock::now();
  const Result l = run("run " + kManifest.string() + " --out " + local.string() + " --quiet");
  const double local_s = seconds_since(t0);
  ASSERT_EQ(l.exit_code, 0) << l.output;
  t0 = std::chrono::steady_clock::now();
  const Result s = run("run " + kManifest.string() + " --out " + slurm.string() + " --plain" + kSlurm);
  const double slurm_s = seconds_since(t0);
  ASSERT_EQ(s.exit_code, 0) << s.output;
  std::printf("%s: local backend %.1f s, slurm backend %.1f s\n", kManifest.filename().c_str(), local_s, slurm_s);

  const std::set<std::string> jobs = job_names(kManifest);
  const auto files = artifact_files(slurm);
  std::set<std::string> with_artifact;
  for (const auto& [file, hash] : files) with_artifact.insert(file.substr(0, file.find(':')));
  EXPECT_EQ(with_artifact, jobs);
  EXPECT_EQ(files, artifact_files(local));
  EXPECT_NE(s.output.find(std::to_string(jobs.size()) + " jobs ran, 0 reused, 0 failed"), std::string::npos)
      << s.output;
  EXPECT_NE(s.output.find("queued   "), std::string::npos) << s.output;
  EXPECT_FALSE(arrays_of(slurm).empty());
  size_t slurm_logs = 0;
  for (const auto& e : fs::directory_iterator(slurm / "slurm/logs")) slurm_logs += e.path().extension() == ".out";
  EXPECT_EQ(slurm_logs, jobs.size());
  // The run index is the local backend's: every job named, done, with its artifact folder.
  std::ifstream index_file(slurm / "index.json");
  ASSERT_TRUE(index_file) << "no index.json in " << slurm;
  const nlohmann::json index = nlohmann::json::parse(index_file);
  std::set<std::string> indexed;
  for (const auto& [name, j] : index.at("jobs").items()) {
    indexed.insert(name);
    EXPECT_EQ(j.at("state"), "done") << name;
    EXPECT_TRUE(fs::is_directory(slurm / j.at("artifact").get<std::string>())) << name;
  }
  EXPECT_EQ(indexed, jobs);

  // One artifact gone: the rerun submits one array of one task.
  const size_t arrays_before = arrays_of(slurm).size();
  const runner::Graph graph = runner::plan(runner::load_manifest(kManifest, {}));
  const runner::Job& last = graph.jobs().back();
  fs::remove_all(runner::ArtifactStore(slurm).dir(last));
  const Result again = run("run " + kManifest.string() + " --out " + slurm.string() + " --plain" + kSlurm);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("1 jobs ran, " + std::to_string(jobs.size() - 1) + " reused"), std::string::npos)
      << again.output;
  EXPECT_EQ(arrays_of(slurm).size(), arrays_before + 1);
  EXPECT_EQ(artifact_files(slurm), artifact_files(local));
  fs::remove_all(local);
  fs::remove_all(slurm);
}

TEST_F(Slurm, FailingTaskIsNamedWithItsLogAndItsSlurmLog) {
  const fs::path dir = fresh_dir("failing");
  // One dataset frame per episode is too few for the VAE.
  const Result r = run("run " + kFailing.string() + " --out " + dir.string() + " --plain --set sim.dataset_every=1000" +
                       kSlurm);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("2 jobs ran, 0 reused, 1 failed"), std::string::npos) << r.output;
  const std::regex failed("FAILED vae/fov87\\.0: slurm task [0-9]+_0 FAILED, exit code 1:0; log: (\\S+); "
                          "slurm log: (\\S+); last line: .*too few frames for the VAE");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, failed)) << r.output;
  EXPECT_NE(runner::read_file(m[1].str()).find("too few frames for the VAE"), std::string::npos);
  EXPECT_NE(runner::read_file(m[2].str()).find("pernav task: exit code 1"), std::string::npos)
      << runner::read_file(m[2].str());
  fs::remove_all(dir);
}

TEST_F(Slurm, FailingSetupLineIsNamedFromTheSlurmLog) {
  const fs::path dir = fresh_dir("setup");
  const Result r = run("run " + kFailing.string() + " --out " + dir.string() +
                       " --plain --slurm-setup 'echo preparing' --slurm-setup 'test -d /no/such/folder'" + kSlurm);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("0 jobs ran, 0 reused, 2 failed, 1 skipped"), std::string::npos) << r.output;
  const std::regex failed("FAILED sim/office/mode1: slurm task [0-9]+_0 FAILED, exit code 1:0; the job did not "
                          "start; slurm log: (\\S+); last line: pernav task: setup failed \\(exit code 1\\): "
                          "test -d /no/such/folder");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, failed)) << r.output;
  EXPECT_NE(runner::read_file(m[1].str()).find("preparing\n"), std::string::npos);
  fs::remove_all(dir);
}

TEST_F(Slurm, InterruptedRunCancelsItsArrays) {
  const fs::path dir = fresh_dir("interrupt");
  const fs::path output = dir.string() + ".out";
  fs::create_directories(dir);
  // Episodes enough for the sim tasks to outlive the wait.
  const pid_t pid = start_runner({"run", kFailing.string(), "--out", dir.string(), "--plain", "--set",
                                  "sim.episodes=2000", "--backend", "slurm", "--slurm-poll", "0.3"},
                                 output);
  ASSERT_TRUE(wait_until_running(dir)) << runner::read_file(output);
  ::kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << runner::read_file(output);
  const std::vector<std::string> arrays = arrays_of(dir);
  EXPECT_EQ(queued_tasks(arrays), 0);
  EXPECT_NE(runner::read_file(output).find("interrupted: cancelled Slurm arrays " + arrays.front()),
            std::string::npos)
      << runner::read_file(output);
  fs::remove_all(dir);
  fs::remove(output);
}

TEST_F(Slurm, LeftRunningArraysAreAdoptedByASecondRun) {
  const fs::path dir = fresh_dir("leave");
  const fs::path output = dir.string() + ".out", second_output = dir.string() + ".second.out";
  fs::create_directories(dir);
  const std::vector<std::string> args = {"run", kFailing.string(), "--out", dir.string(), "--plain", "--set",
                                         "sim.episodes=2000", "--backend", "slurm", "--slurm-poll", "0.3"};
  std::vector<std::string> leave = args;
  leave.push_back("--slurm-leave-running");
  const pid_t pid = start_runner(leave, output);
  ASSERT_TRUE(wait_until_running(dir)) << runner::read_file(output);
  ::kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGINT) << runner::read_file(output);
  const std::vector<std::string> arrays = arrays_of(dir);
  ASSERT_GT(queued_tasks(arrays), 0);

  // The second run takes the queued tasks over instead of submitting their
  // jobs again, and its own SIGTERM then cancels them.
  const pid_t second = start_runner(args, second_output);
  const auto t0 = std::chrono::steady_clock::now();
  while (runner::read_file(second_output).find("adopted  ") == std::string::npos && seconds_since(t0) < 60) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const std::string seen = runner::read_file(second_output);
  EXPECT_NE(seen.find("note     adopted slurm array " + arrays.front() + " ("), std::string::npos) << seen;
  EXPECT_TRUE(std::regex_search(seen, std::regex("adopted  sim/\\S+  slurm " + arrays.front() + "_[0-9]+ \\(")))
      << seen;
  const Result st = run("status " + kFailing.string() + " --out " + dir.string() + " --set sim.episodes=2000");
  EXPECT_NE(st.output.find("note: adopted slurm array " + arrays.front() + " ("), std::string::npos) << st.output;
  EXPECT_EQ(arrays_of(dir), arrays) << "the second run submitted the adopted jobs again";
  ::kill(second, SIGTERM);
  ASSERT_EQ(::waitpid(second, &status, 0), second);
  EXPECT_NE(runner::read_file(second_output).find("interrupted: cancelled Slurm arrays " + arrays.front()),
            std::string::npos)
      << runner::read_file(second_output);
  EXPECT_EQ(queued_tasks(arrays), 0);
  fs::remove_all(dir);
  fs::remove(output);
  fs::remove(second_output);
}

}  // namespace
