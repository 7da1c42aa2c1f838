// The Slurm backend on the two-node cluster the CTest fixture starts
// (scripts/slurm-start.sh --nodes 2: nodes n1 and n2 with one CPU each,
// sharing this machine's file system): the ci manifest's jobs land on both
// nodes, those of one stage at once; the golden holds and the artifacts are
// a local run's. Then n1 dies (scripts/slurm-node.sh kill) under a training
// job: the runner submits that job again, it runs on n2, and the run ends
// with the golden holding and `runner status` naming the lost task.
// Where a task ran comes from two places: the task's own Slurm log
// ($SLURMD_NODENAME) and slurmctld (`scontrol show job`, NodeList); the spread
// test also checks them against `sacct -c`, the job completion log.
#include <ctime>
#include <iomanip>
#include <map>

#include "slurm_helpers.h"

namespace {

using namespace slurm_test;

const fs::path kManifest = PERNAV_SLURM_MANIFEST;
const fs::path kState = PERNAV_CLUSTER_STATE;
const fs::path kNodeScript = fs::path(PERNAV_SOURCE_DIR) / "scripts/slurm-node.sh";

// The local backend's run of the manifest, the reference for every test here;
// the second test finds it complete and reuses it.
fs::path local_reference() {
  const fs::path dir = fs::path(PERNAV_WORK_DIR) / "local-reference";
  const Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return dir;
}

struct TaskRun {
  std::string task;      // ARRAY_INDEX
  std::string job;       // the job's name, from its job file
  std::string log_node;  // $SLURMD_NODENAME, as the task script logged it
  bool finished = false; // the task script logged its exit code
  std::string state, ctld_node;  // slurmctld's word, while it still knows the task
  std::string slurm_job_id;       // the task's own job id (JobId), which sacct -c names it by
  std::time_t start = 0, end = 0;
};

std::time_t parse_time(const std::string& s) {
  std::tm tm{};
  std::istringstream in(s);
  in >> std::get_time(&tm, "%Y-%m-%dT%H:%M:%S");
  if (in.fail()) return 0;
  tm.tm_isdst = -1;
  return std::mktime(&tm);
}

std::string scontrol_field(const std::string& text, const std::string& name) {
  const std::string key = " " + name + "=";
  const std::string padded = " " + text;
  const auto at = padded.find(key);
  if (at == std::string::npos) return "";
  const auto begin = at + key.size();
  return padded.substr(begin, padded.find_first_of(" \n", begin) - begin);
}

// Every task of the run folder's arrays, from its Slurm log and from scontrol.
std::vector<TaskRun> task_runs(const fs::path& run_dir) {
  std::vector<TaskRun> out;
  const std::regex head("^pernav task ([0-9]+_[0-9]+) on node (\\S+) \\(host [^)]*\\): (\\S+)$");
  for (const auto& e : fs::directory_iterator(run_dir / "slurm/logs")) {
    TaskRun t;
    std::istringstream lines(runner::read_file(e.path()));
    for (std::string line; std::getline(lines, line);) {
      std::smatch m;
      if (std::regex_match(line, m, head)) {
        t.task = m[1];
        t.log_node = m[2];
        t.job = json::parse(runner::read_file(m[3].str())).at("name").get<std::string>();
      }
      if (line.rfind("pernav task: exit code ", 0) == 0) t.finished = true;
    }
    if (t.task.empty()) continue;
    const Result r = shell("scontrol -o show job " + t.task);
    if (r.exit_code == 0) {
      t.state = scontrol_field(r.output, "JobState");
      t.ctld_node = scontrol_field(r.output, "NodeList");
      t.slurm_job_id = scontrol_field(r.output, "JobId");
      t.start = parse_time(scontrol_field(r.output, "StartTime"));
      t.end = parse_time(scontrol_field(r.output, "EndTime"));
    }
    out.push_back(t);
  }
  // In submission order: array id, then index.
  const auto order = [](const TaskRun& t) {
    return std::make_pair(std::stol(t.task), std::stol(t.task.substr(t.task.find('_') + 1)));
  };
  std::sort(out.begin(), out.end(), [&](const TaskRun& a, const TaskRun& b) { return order(a) < order(b); });
  return out;
}

void print_task_runs(const std::vector<TaskRun>& runs) {
  for (const TaskRun& t : runs) {
    std::printf("  task %-8s node %-3s (slurmctld: %-3s %-9s) %s\n", t.task.c_str(), t.log_node.c_str(),
                t.ctld_node.empty() ? "-" : t.ctld_node.c_str(), t.state.empty() ? "forgotten" : t.state.c_str(),
                t.job.c_str());
  }
}

// sacct -c (the job completion log, slurm-start.sh's JobCompType=jobcomp/filetxt;
// accounting storage would need slurmdbd): job id -> "NODE STATE". Its
// complaints about the array fields it cannot print go to stderr.
std::map<std::string, std::string> sacct_completions() {
  const Result r = shell("sacct -c -n -P --format=JobID,NodeList,State 2>/dev/null");
  std::map<std::string, std::string> out;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);) {
    const auto a = line.find('|'), b = line.rfind('|');
    if (a == std::string::npos || a == b) continue;
    out[line.substr(0, a)] = line.substr(a + 1, b - a - 1) + " " + line.substr(b + 1);
  }
  return out;
}

std::string stage_of(const std::string& job) { return job.substr(0, job.find('/')); }

class SlurmTwoNodes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { ::setenv("SLURM_CONF", PERNAV_SLURM_CONF, 0); }
};

TEST_F(SlurmTwoNodes, JobsOfAStageRunOnBothNodesAtOnceAndTheGoldenHolds) {
  const Result nodes = shell("sinfo -h -N -o '%N %t %c'");
  ASSERT_EQ(nodes.output, "n1 idle 1\nn2 idle 1\n") << "the fixture's cluster is not two idle one-CPU nodes";
  const fs::path local = local_reference();
  const fs::path dir = fresh_dir("spread");
  const auto t0 = std::chrono::steady_clock::now();
  const Result s = run("run " + kManifest.string() + " --out " + dir.string() +
                       " --plain --backend slurm --slurm-poll 0.3");
  const double wall_s = seconds_since(t0);
  ASSERT_EQ(s.exit_code, 0) << s.output;
  std::printf("%s on two nodes: %.1f s\n", kManifest.filename().c_str(), wall_s);

  const std::set<std::string> jobs = job_names(kManifest);
  EXPECT_NE(s.output.find(std::to_string(jobs.size()) + " jobs ran, 0 reused, 0 failed"), std::string::npos)
      << s.output;
  const std::vector<TaskRun> runs = task_runs(dir);
  print_task_runs(runs);
  ASSERT_EQ(runs.size(), jobs.size());
  std::set<std::string> ran, nodes_used;
  size_t known = 0;
  for (const TaskRun& t : runs) {
    ran.insert(t.job);
    nodes_used.insert(t.log_node);
    EXPECT_TRUE(t.finished) << t.task;
    if (t.state.empty()) continue;  // older than MinJobAge
    ++known;
    EXPECT_EQ(t.state, "COMPLETED") << t.task;
    EXPECT_EQ(t.ctld_node, t.log_node) << t.task << ": slurmctld and the task's log disagree on its node";
  }
  EXPECT_EQ(ran, jobs);
  EXPECT_EQ(nodes_used, (std::set<std::string>{"n1", "n2"}));
  EXPECT_GT(known, jobs.size() / 2) << "slurmctld forgot most tasks: the run took longer than MinJobAge";
  // Slurm's own record of where each task ran, as a cluster's users read it.
  const std::map<std::string, std::string> sacct = sacct_completions();
  std::printf("sacct -c (job id, node, state):\n");
  for (const TaskRun& t : runs) {
    if (t.slurm_job_id.empty()) continue;
    const auto it = sacct.find(t.slurm_job_id);
    ASSERT_NE(it, sacct.end()) << "sacct -c has no record of task " << t.task << " (job id " << t.slurm_job_id << ")";
    EXPECT_EQ(it->second, t.log_node + " COMPLETED") << t.task;
    std::printf("  %-6s %-8s %s  %s\n", t.slurm_job_id.c_str(), t.task.c_str(), it->second.c_str(), t.job.c_str());
  }
  // The done lines name the node as the logs do.
  for (const TaskRun& t : runs) {
    EXPECT_TRUE(std::regex_search(s.output, std::regex("done +" + std::regex_replace(t.job, std::regex("[.]"), "\\.") +
                                                       "  [0-9.]+ s on " + t.log_node + "\n")))
        << t.job << " on " << t.log_node;
  }

  // Two tasks of one stage, one on each node, running in the same seconds.
  std::string overlap;
  for (const TaskRun& a : runs) {
    for (const TaskRun& b : runs) {
      if (a.ctld_node == "n1" && b.ctld_node == "n2" && stage_of(a.job) == stage_of(b.job) && a.start < b.end &&
          b.start < a.end) {
        overlap = a.job + " (n1) and " + b.job + " (n2)";
      }
    }
  }
  EXPECT_FALSE(overlap.empty()) << "no stage had tasks running on both nodes at once";
  std::printf("at once on both nodes: %s\n", overlap.c_str());

  const Result golden = run("golden " + kManifest.string() + " --out " + dir.string());
  EXPECT_EQ(golden.exit_code, 0) << golden.output;
  EXPECT_EQ(artifact_files(dir), artifact_files(local));
  fs::remove_all(dir);
}

// The first training task of this run that runs on n1, is not one of
// `passed_over` and has made its temporary artifact folder, as (Slurm task,
// job name); empty if there is none yet.
std::pair<std::string, std::string> started_training_on_n1(const fs::path& dir, const runner::Graph& graph,
                                                           const runner::ArtifactStore& store,
                                                           const std::set<std::string>& passed_over) {
  const std::vector<std::string> arrays = arrays_of(dir);
  std::istringstream lines(shell("squeue -h -w n1 -t RUNNING -o '%F_%K %j'").output);
  for (std::string task, name; lines >> task >> name;) {
    if (name != "pernav-train" || passed_over.count(task) ||
        std::find(arrays.begin(), arrays.end(), task.substr(0, task.find('_'))) == arrays.end()) {
      continue;
    }
    const fs::path log = dir / "slurm/logs" / (task + ".out");
    const std::regex head("on node n1 \\(host [^)]*\\): (\\S+)");
    std::smatch m;
    const std::string text = fs::exists(log) ? runner::read_file(log) : "";
    if (!std::regex_search(text, m, head)) continue;
    const std::string name_of_job = json::parse(runner::read_file(m[1].str())).at("name").get<std::string>();
    const runner::Job* job = graph.find(name_of_job);
    if (!job) continue;
    const std::string prefix = ".tmp-" + store.dir(*job).filename().string() + "-";
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(store.dir(*job).parent_path(), ec)) {
      if (e.path().filename().string().rfind(prefix, 0) == 0) return {task, name_of_job};
    }
  }
  return {};
}

// Whether the task has put its artifact in place or logged its exit: then
// losing its node loses nothing, and the runner takes the artifact.
bool task_ended(const fs::path& dir, const runner::Graph& graph, const runner::ArtifactStore& store,
                const std::string& task, const std::string& job_name) {
  const fs::path log = dir / "slurm/logs" / (task + ".out");
  if (fs::exists(log) && runner::read_file(log).find("pernav task: exit code ") != std::string::npos) return true;
  const runner::Job* job = graph.find(job_name);
  return job && store.check(*job, nullptr) == runner::ArtifactStore::State::kComplete;
}

// Brings the node back however the test ends, so the cluster is whole for the
// next test and the stop script finds every slurmd it knows.
struct NodeBack {
  std::string node;
  ~NodeBack() {
    const Result r = shell("bash " + kNodeScript.string() + " start " + kState.string() + " " + node);
    EXPECT_EQ(r.exit_code, 0) << r.output;
  }
};

TEST_F(SlurmTwoNodes, LostNodeJobsAreSubmittedAgainAndTheGoldenHolds) {
  const fs::path local = local_reference();
  const fs::path dir = fresh_dir("lost");
  const fs::path output = dir.string() + ".out";

  // A training task running on n1 that has started its work (its temporary
  // artifact folder exists) and, with the node frozen, has not ended it. A ci
  // training takes a second or two, which a loaded machine can spend between
  // the choice and the freeze: a run that ends with none caught (seen in CI,
  // with four trainings on n1) has lost no node and tested nothing, so the run
  // is made again from nothing, three times at most.
  const runner::Graph graph = runner::plan(runner::load_manifest(kManifest, {}));
  const runner::ArtifactStore store(dir);
  // A task that ended stays in squeue until its script exits: passed over once, never chosen again.
  std::string victim_task, victim_job;
  std::set<std::string> passed_over;
  auto t0 = std::chrono::steady_clock::now();
  pid_t pid = -1;
  for (int attempt = 1; attempt <= 3 && victim_task.empty(); ++attempt) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    passed_over.clear();
    t0 = std::chrono::steady_clock::now();
    pid = start_runner({"run", kManifest.string(), "--out", dir.string(), "--plain", "--backend", "slurm",
                        "--slurm-poll", "0.3"},
                       output);
    while (victim_task.empty() && seconds_since(t0) < 600) {
      int ended = 0;
      if (::waitpid(pid, &ended, WNOHANG) == pid) {
        std::printf("attempt %d: the run ended before a training task could be caught on n1 (%d passed over)\n",
                    attempt, int(passed_over.size()));
        break;
      }
      const auto [task, job] = started_training_on_n1(dir, graph, store, passed_over);
      if (task.empty()) {  // a ci training runs for a second or two: look often
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      const Result frozen = shell("bash " + kNodeScript.string() + " freeze " + kState.string() + " n1");
      ASSERT_EQ(frozen.exit_code, 0) << frozen.output;
      if (!task_ended(dir, graph, store, task, job)) {
        victim_task = task;
        victim_job = job;
        break;
      }
      passed_over.insert(task);
      const Result thawed = shell("bash " + kNodeScript.string() + " thaw " + kState.string() + " n1");
      ASSERT_EQ(thawed.exit_code, 0) << thawed.output;
    }
  }
  ASSERT_FALSE(victim_task.empty()) << "no training task ran on n1\n" << runner::read_file(output);
  NodeBack back{"n1"};
  const Result killed = shell("bash " + kNodeScript.string() + " kill " + kState.string() + " n1");
  ASSERT_EQ(killed.exit_code, 0) << killed.output;
  std::printf("killed n1 under %s (%s) after %.1f s (%d trainings ended before n1 froze): %s", victim_task.c_str(),
              victim_job.c_str(), seconds_since(t0), int(passed_over.size()), killed.output.c_str());

  // While the run goes on, status already tells of the lost task.
  bool asked_mid_run = false;
  int status = 0;
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (seconds_since(t0) > 800) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, &status, 0);
      FAIL() << "the run did not end in 800 s\n" << runner::read_file(output);
    }
    if (!asked_mid_run && runner::read_file(output).find("resubmitted " + victim_job) != std::string::npos) {
      const Result st = run("status " + kManifest.string() + " --out " + dir.string() + " --jobs");
      EXPECT_NE(st.output.find("lost on the way: slurm task " + victim_task + " NODE_FAIL on n1"), std::string::npos)
          << st.output;
      asked_mid_run = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  const std::string out = runner::read_file(output);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  std::printf("%s with n1 lost: %.1f s\n", kManifest.filename().c_str(), seconds_since(t0));
  EXPECT_TRUE(asked_mid_run) << "the run ended before status was asked\n" << out;

  const std::set<std::string> jobs = job_names(kManifest);
  EXPECT_NE(out.find(std::to_string(jobs.size()) + " jobs ran, 0 reused, 0 failed"), std::string::npos) << out;
  EXPECT_NE(out.find("resubmitted " + victim_job + "  slurm task " + victim_task +
                     " NODE_FAIL on n1, exit code 0:0; submitted again (1 of 2 retries)"),
            std::string::npos)
      << out;

  // The killed attempt never ended; the job ran to its end again on n2.
  const std::vector<TaskRun> runs = task_runs(dir);
  print_task_runs(runs);
  int attempts = 0;
  for (const TaskRun& t : runs) {
    if (t.job != victim_job) continue;
    ++attempts;
    if (t.task == victim_task) {
      EXPECT_EQ(t.log_node, "n1");
      EXPECT_FALSE(t.finished) << "the killed task logged its end";
      EXPECT_EQ(t.state, "NODE_FAIL");
    } else {
      EXPECT_EQ(t.log_node, "n2");
      EXPECT_TRUE(t.finished);
      EXPECT_EQ(t.state, "COMPLETED");
    }
  }
  EXPECT_EQ(attempts, 2);
  EXPECT_EQ(runs.size(), jobs.size() + 1);

  // Its half-written folder is still there, beside a complete artifact that
  // is not it.
  const runner::Job& victim = graph.at(victim_job);
  std::string problem;
  EXPECT_EQ(store.check(victim, &problem), runner::ArtifactStore::State::kComplete) << problem;
  int temporaries = 0;
  for (const auto& e : fs::directory_iterator(store.dir(victim).parent_path())) {
    temporaries += e.path().filename().string().rfind(".tmp-" + store.dir(victim).filename().string() + "-", 0) == 0;
  }
  EXPECT_EQ(temporaries, 1) << "the killed attempt's temporary folder";

  const Result st = run("status " + kManifest.string() + " --out " + dir.string() + " --jobs");
  EXPECT_EQ(st.exit_code, 0) << st.output;
  EXPECT_TRUE(std::regex_search(st.output, std::regex(std::regex_replace(victim_job, std::regex("[.]"), "\\.") +
                                                      " +train +done .*\n +lost on the way: slurm task " +
                                                      victim_task + " NODE_FAIL on n1")))
      << st.output;
  std::smatch line;
  if (std::regex_search(out, line, std::regex("resubmitted [^\n]*\n"))) std::printf("runner: %s", line.str().c_str());
  if (std::regex_search(st.output, line, std::regex(" +lost on the way: [^\n]*\n"))) {
    std::printf("runner status --jobs: %s", line.str().c_str());
  }
  const Result summary = run("status " + kManifest.string() + " --out " + dir.string());
  EXPECT_NE(summary.output.find("1 jobs had their Slurm task lost"), std::string::npos) << summary.output;

  const Result golden = run("golden " + kManifest.string() + " --out " + dir.string());
  EXPECT_EQ(golden.exit_code, 0) << golden.output;
  EXPECT_EQ(artifact_files(dir), artifact_files(local));
  fs::remove_all(dir);
  fs::remove(output);
}

// The run folder's tasks Slurm still holds, as ARRAY_INDEX -> "STATE ARRAYNAME"
// (pernav-STAGE): those whose working directory is the folder, so that an
// array missing from slurm/arrays.txt counts too.
std::map<std::string, std::string> queued_states(const fs::path& run_dir) {
  const std::string folder = fs::absolute(run_dir).lexically_normal().string();
  std::map<std::string, std::string> out;
  std::istringstream lines(shell("squeue -h --me -r -o '%F_%K %T %j %Z'").output);
  for (std::string task, state, name, workdir; lines >> task >> state >> name >> workdir;) {
    if (fs::path(workdir).lexically_normal().string() == folder) out[task] = state + " " + name;
  }
  return out;
}

// Drops the last line of slurm/arrays.txt, as a runner killed between its
// sbatch and the line's write leaves it; returns the array it named.
std::string forget_last_array(const fs::path& run_dir) {
  const fs::path file = run_dir / "slurm/arrays.txt";
  std::vector<std::string> lines;
  std::istringstream in(runner::read_file(file));
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  if (lines.empty()) return "";
  const std::string dropped = lines.back().substr(0, lines.back().find(' '));
  lines.pop_back();
  std::ofstream out(file, std::ios::trunc);
  for (const std::string& line : lines) out << line << "\n";
  return dropped;
}

TEST_F(SlurmTwoNodes, KilledRunnerArraysAreAdoptedAndTheGoldenHolds) {
  const fs::path local = local_reference();
  const fs::path dir = fresh_dir("killed");
  const fs::path output = dir.string() + ".out";
  fs::create_directories(dir);
  const std::vector<std::string> args = {"run", kManifest.string(), "--out", dir.string(), "--plain",
                                         "--backend", "slurm", "--slurm-poll", "0.3"};
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = start_runner(args, output);

  // Killed under a training (the work a restart must not throw away) with
  // other tasks pending behind it.
  std::map<std::string, std::string> at_kill;
  const auto count = [&at_kill](const std::string& prefix) {
    return std::count_if(at_kill.begin(), at_kill.end(), [&](const auto& t) { return t.second.rfind(prefix, 0) == 0; });
  };
  while (seconds_since(t0) < 600) {
    int ended = 0;
    if (::waitpid(pid, &ended, WNOHANG) == pid) {
      FAIL() << "the run ended before a training ran with a task pending\n" << runner::read_file(output);
    }
    at_kill = queued_states(dir);
    if (count("RUNNING pernav-train") >= 1 && count("PENDING") >= 1) break;
    at_kill.clear();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_FALSE(at_kill.empty()) << "no training ran with a task pending\n" << runner::read_file(output);
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const double killed_after_s = seconds_since(t0);
  // The runner may have submitted more between the look and the kill.
  at_kill = queued_states(dir);
  std::printf("runner killed -9 after %.1f s with these tasks queued:\n", killed_after_s);
  for (const auto& [task, state] : at_kill) std::printf("  %s %s\n", task.c_str(), state.c_str());
  // Killed between an sbatch and its line in arrays.txt: the array's comment
  // still names its list file, so it is adopted, not cancelled.
  const std::string unrecorded = forget_last_array(dir);
  ASSERT_FALSE(unrecorded.empty());
  std::printf("array %s dropped from slurm/arrays.txt\n", unrecorded.c_str());

  const auto t1 = std::chrono::steady_clock::now();
  const Result again = run([&] {
    std::string line;
    for (const std::string& a : args) line += (line.empty() ? "" : " ") + a;
    return line;
  }());
  const double restart_s = seconds_since(t1);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  std::printf("%s: killed after %.1f s, the restarted run took %.1f s (%.1f s in all)\n", kManifest.filename().c_str(),
              killed_after_s, restart_s, seconds_since(t0));
  EXPECT_NE(again.output.find("runner.lock: runner process " + std::to_string(pid) + " died holding it"),
            std::string::npos)
      << again.output;

  // What it adopted: tasks the killed runner had queued, each named once.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(again.output, m,
                                std::regex("note +(adopted slurm arrays? [^\n]* from runner process " +
                                           std::to_string(pid) + ", which was killed[^\n]*)\n")))
      << again.output;
  const std::string note = m[1];
  std::printf("runner: %s\n", note.c_str());
  std::set<std::string> adopted_jobs;
  const std::regex adopted_line("adopted +(\\S+)  slurm ([0-9]+_[0-9]+) \\((\\w+)\\)\n");
  for (auto it = std::sregex_iterator(again.output.begin(), again.output.end(), adopted_line);
       it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE(at_kill.count((*it)[2])) << (*it)[2] << " was not queued when the runner was killed";
    EXPECT_TRUE(adopted_jobs.insert((*it)[1]).second) << (*it)[1] << " adopted twice";
  }
  EXPECT_FALSE(adopted_jobs.empty()) << again.output;
  // Tasks keep running while no runner watches: one that finished its job
  // after the kill may still be leaving the queue at the restart, and is
  // cancelled as complete. Any other reason is a task the restart lost.
  const std::regex cancelled("cancelled slurm tasks ([^\n]*) left by runner process [0-9]+: ([^\n]*)\n");
  for (auto it = std::sregex_iterator(again.output.begin(), again.output.end(), cancelled);
       it != std::sregex_iterator(); ++it) {
    EXPECT_EQ((*it)[2].str(), "its job is complete or not in this run's graph") << (*it)[1] << "\n" << again.output;
  }

  // Every job ran once: no adopted job was submitted again.
  const std::set<std::string> jobs = job_names(kManifest);
  const std::vector<TaskRun> runs = task_runs(dir);
  print_task_runs(runs);
  std::map<std::string, int> finished;
  for (const TaskRun& t : runs) finished[t.job] += t.finished;
  for (const std::string& job : jobs) EXPECT_EQ(finished[job], 1) << job;
  EXPECT_EQ(runs.size(), jobs.size());
  EXPECT_EQ(queued_states(dir).size(), 0u) << "a task of the run is still in the queue";

  // Nothing half-written is left or taken: no temporary folder, every
  // artifact a local run's.
  for (const auto& f : fs::recursive_directory_iterator(dir / "artifacts")) {
    EXPECT_NE(f.path().filename().string().rfind(".tmp-", 0), 0u) << f.path();
  }
  const Result st = run("status " + kManifest.string() + " --out " + dir.string());
  EXPECT_EQ(st.exit_code, 0) << st.output;
  EXPECT_NE(st.output.find("note: " + note + "\n"), std::string::npos) << st.output;
  std::printf("runner status: note: %s\n", note.c_str());
  const Result golden = run("golden " + kManifest.string() + " --out " + dir.string());
  EXPECT_EQ(golden.exit_code, 0) << golden.output;
  EXPECT_EQ(artifact_files(dir), artifact_files(local));
  fs::remove_all(dir);
  fs::remove(output);
}

// A trace without its jobs_wall_s column, the one that depends on the machine.
std::string without_wall(const fs::path& trace) {
  std::istringstream lines(runner::read_file(trace));
  std::string out, line;
  long column = -1;
  while (std::getline(lines, line)) {
    std::vector<std::string> fields;
    std::istringstream cells(line);
    for (std::string f; std::getline(cells, f, ',');) fields.push_back(f);
    if (column < 0) column = std::find(fields.begin(), fields.end(), "jobs_wall_s") - fields.begin();
    if (column < long(fields.size())) fields.erase(fields.begin() + column);
    for (size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
    out += "\n";
  }
  return out;
}

TEST_F(SlurmTwoNodes, TuneOnTheClusterGivesTheLocalTrace) {
  const fs::path manifest = fs::path(PERNAV_SOURCE_DIR) / "experiments/tune_ci.toml";
  const fs::path golden = fs::path(PERNAV_SOURCE_DIR) / "experiments/tune_ci.trace.csv";
  const fs::path local = fresh_dir("tune-local"), dir = fresh_dir("tune-slurm");
  const fs::path output = dir.string() + ".out";
  auto t0 = std::chrono::steady_clock::now();
  const Result l = run("tune " + manifest.string() + " --out " + local.string());
  const double local_s = seconds_since(t0);
  ASSERT_EQ(l.exit_code, 0) << l.output;

  t0 = std::chrono::steady_clock::now();
  fs::create_directories(dir);
  const pid_t pid = start_runner({"tune", manifest.string(), "--out", dir.string(), "--backend", "slurm",
                                  "--slurm-poll", "0.3"},
                                 output);
  // While it runs, the folder is the search's: a run is refused.
  while (arrays_of(dir).empty() && seconds_since(t0) < 300) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const Result refused = run("run " + manifest.string() + " --out " + dir.string() + " --backend slurm");
  EXPECT_EQ(refused.exit_code, 4) << refused.output;
  EXPECT_NE(refused.output.find("in use by another runner: process " + std::to_string(pid)), std::string::npos)
      << refused.output;
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const double slurm_s = seconds_since(t0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << runner::read_file(output);
  std::printf("%s: local tune %.1f s, slurm tune on two nodes %.1f s\n", manifest.filename().c_str(), local_s, slurm_s);

  EXPECT_EQ(without_wall(dir / "tune/trace.csv"), runner::read_file(golden));
  EXPECT_EQ(without_wall(dir / "tune/trace.csv"), without_wall(local / "tune/trace.csv"));

  // Every candidate's jobs are in the index, under its evaluation, finished.
  const json index = json::parse(runner::read_file(dir / "index.json"));
  std::map<std::string, std::set<std::string>> by_group;
  for (const auto& [name, j] : index.at("jobs").items()) {
    const std::string group = j.value("group", "");
    EXPECT_EQ(name.rfind(group + "/", 0), 0u) << name;
    by_group[group].insert(name.substr(group.size() + 1));
    EXPECT_TRUE(j.at("state") == "done" || j.at("state") == "reused") << name << ": " << j.dump();
  }
  EXPECT_EQ(by_group.size(), 4u);
  for (int e = 0; e < 4; ++e) {
    const std::set<std::string>& names = by_group["evaluation" + std::to_string(e)];
    EXPECT_TRUE(names.count("train/VAE-HA/seed0")) << "evaluation " << e;
    EXPECT_TRUE(names.count("analysis/seed0")) << "evaluation " << e;
  }

  // Each candidate's training went to the cluster as a task of its own.
  const std::vector<TaskRun> runs = task_runs(dir);
  print_task_runs(runs);
  std::set<std::string> nodes_used;
  int trainings = 0;
  for (const TaskRun& t : runs) {
    EXPECT_TRUE(t.finished) << t.task;
    nodes_used.insert(t.log_node);
    trainings += t.job == "train/VAE-HA/seed0";
  }
  EXPECT_EQ(trainings, 4);
  EXPECT_EQ(nodes_used, (std::set<std::string>{"n1", "n2"}));
  fs::remove_all(local);
  fs::remove_all(dir);
  fs::remove(output);
}

}  // namespace
