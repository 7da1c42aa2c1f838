// The shared progress display of the backends (backend_common.h).
#include "backend_common.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;
using Status = JobOutcome::Status;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = long(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

void add_progress(Running& r, const char* bytes, size_t n) {
  r.buffer.append(bytes, n);
  size_t nl;
  while ((nl = r.buffer.find('\n')) != std::string::npos) {
    const std::string line = r.buffer.substr(0, nl);
    r.buffer.erase(0, nl + 1);
    try {
      const json j = json::parse(line);
      r.done = j.value("done", int64_t(0));
      r.total = j.value("total", int64_t(0));
      r.unit = j.value("unit", std::string());
      if (r.rate_t0 < 0) {
        r.rate_t0 = seconds_since(r.started);
        r.rate_done0 = r.done;
      }
    } catch (const std::exception&) {
      // A malformed progress line is the job's bug, not a reason to stop the run.
    }
  }
}

std::string last_log_line(const std::filesystem::path& log) {
  try {
    std::string text = read_file(log);
    text = text.substr(0, text.find_last_not_of('\n') + 1);
    const auto last = text.rfind('\n');
    return last == std::string::npos ? text : text.substr(last + 1);
  } catch (const std::exception&) {
    return "";
  }
}

namespace {
double rate(const Running& r) {
  const double t = seconds_since(r.started);
  if (r.rate_t0 < 0 || t - r.rate_t0 < 0.5) return 0.0;
  return double(r.done - r.rate_done0) / (t - r.rate_t0);
}
double eta(const Running& r) {
  const double v = rate(r);
  return v > 0 ? double(r.total - r.done) / v : -1.0;
}
std::string line(const Running& r) {
  char buf[256];
  const double frac = r.total > 0 ? double(r.done) / double(r.total) : 0.0;
  const int filled = int(frac * 20 + 0.5);
  std::string bar(size_t(filled), '#');
  bar.resize(20, '.');
  std::snprintf(buf, sizeof buf, "%-40s [%s] %5.1f%%  %lld/%lld %s  %.1f %s/s  ETA %s",
                r.job->name.c_str(), bar.c_str(), 100 * frac, (long long)r.done, (long long)r.total,
                r.unit.c_str(), rate(r), r.unit.c_str(), format_duration(eta(r)).c_str());
  return buf;
}
}  // namespace

OverallEta overall_eta(const std::map<std::string, StageTimes>& stages, const std::vector<RunningTime>& running,
                       int slots) {
  std::map<std::string, double> mean_s;
  for (const auto& [stage, t] : stages) {
    if (t.finished_wall_s.empty()) continue;
    double sum = 0.0;
    for (double w : t.finished_wall_s) sum += w;
    mean_s[stage] = sum / double(t.finished_wall_s.size());
  }
  OverallEta eta;
  std::set<std::string> unmeasured;
  double job_seconds = 0.0, longest = 0.0;
  auto add = [&](double s) {
    job_seconds += s;
    longest = std::max(longest, s);
  };
  for (const RunningTime& r : running) {
    if (r.eta_s >= 0) add(r.eta_s);
    else if (mean_s.count(r.stage)) add(std::max(0.0, mean_s[r.stage] - r.elapsed_s));
    else unmeasured.insert(r.stage);
  }
  for (const auto& [stage, t] : stages) {
    if (t.waiting == 0) continue;
    if (!mean_s.count(stage)) {
      unmeasured.insert(stage);
      continue;
    }
    for (int i = 0; i < t.waiting; ++i) add(mean_s[stage]);
  }
  eta.unmeasured.assign(unmeasured.begin(), unmeasured.end());
  const bool anything_measured = job_seconds > 0 || eta.unmeasured.empty();
  eta.seconds = anything_measured ? std::max(job_seconds / double(std::max(1, slots)), longest) : -1.0;
  return eta;
}

std::string eta_text(const OverallEta& eta) {
  std::string names;
  for (const std::string& s : eta.unmeasured) names += (names.empty() ? "" : ", ") + s;
  if (eta.unmeasured.empty()) return "about " + format_duration(eta.seconds) + " left";
  if (eta.seconds < 0) return "time left unknown (" + names + " not measured yet)";
  return "at least " + format_duration(eta.seconds) + " left (" + names + " not measured yet)";
}

Display::Display(OutputMode mode, const Graph& graph, int slots, RunIndex* index)
    : mode_(mode), total_(graph.jobs().size()), slots_(slots), index_(index) {
  if (mode_ == OutputMode::kAuto) mode_ = ::isatty(STDERR_FILENO) ? OutputMode::kTty : OutputMode::kPlain;
  for (const Job& job : graph.jobs()) ++stages_[job.stage].waiting;
}

OverallEta Display::overall_eta_now(const std::vector<Running>& running) const {
  std::vector<RunningTime> times;
  for (const Running& r : running) times.push_back({r.job->stage, seconds_since(r.started), eta(r)});
  return overall_eta(stages_, times, slots_);
}

// The ETA's bookkeeping and the index, from the same events both backends report.
void Display::record(const std::string& what, const Job& job, const std::string& extra) {
  const auto now = std::chrono::steady_clock::now();
  StageTimes& t = stages_[job.stage];
  if (what == "reused" || what == "started" || what == "skipped") t.waiting = std::max(0, t.waiting - 1);
  if (what == "started") started_[job.name] = now;
  // A lost task's job waits to start again.
  if ((what == "resubmitted" || what == "requeued") && started_.erase(job.name)) ++t.waiting;
  double wall = 0.0;
  if (started_.count(job.name)) wall = std::chrono::duration<double>(now - started_[job.name]).count();
  if (what == "done") t.finished_wall_s.push_back(wall);
  if (!index_) return;
  if (what == "reused") index_->set(job, JobState::kReused);
  else if (what == "damaged") index_->set(job, JobState::kDamaged, 0.0, extra);
  else if (what == "started") index_->set(job, JobState::kRunning);
  else if (what == "done") index_->set(job, JobState::kDone);
  else if (what == "failed") index_->set(job, JobState::kFailed, wall, extra);
  else if (what == "skipped") index_->set(job, JobState::kSkipped, 0.0, extra);
  else if (what == "resubmitted" || what == "requeued") index_->lost(job, extra);
}

std::string Display::overall(const std::vector<Running>& running, size_t finished, double t) const {
  std::string text = std::to_string(finished) + "/" + std::to_string(total_) + " jobs done, " +
                     format_duration(t) + " elapsed";
  return text + ", " + eta_text(overall_eta_now(running));
}

void Display::event(const std::string& what, const Job& job, const std::string& extra) {
  record(what, job, extra);
  if (mode_ == OutputMode::kJson) {
    json j = {{"event", what}, {"job", job.name}, {"stage", job.stage}, {"key", job.key.substr(0, 16)}};
    if (!extra.empty()) j["detail"] = extra;
    std::printf("%s\n", j.dump().c_str());
    std::fflush(stdout);
    return;
  }
  if (mode_ == OutputMode::kQuiet && what != "failed") return;
  clear();
  std::fprintf(stderr, "%-8s %s%s%s\n", what.c_str(), job.name.c_str(), extra.empty() ? "" : "  ",
               extra.c_str());
}

void Display::note(const std::string& text) {
  if (mode_ == OutputMode::kJson) {
    std::printf("%s\n", json({{"event", "note"}, {"detail", text}}).dump().c_str());
    std::fflush(stdout);
    return;
  }
  if (mode_ == OutputMode::kQuiet) return;
  clear();
  std::fprintf(stderr, "note     %s\n", text.c_str());
}

void Display::progress(const std::vector<Running>& running, size_t finished) {
  const double t = seconds_since(start_);
  if (mode_ == OutputMode::kJson) {
    if (t - last_ < 1.0) return;
    last_ = t;
    const OverallEta e = overall_eta_now(running);
    std::printf("%s\n", json({{"event", "eta"}, {"finished", finished}, {"total", total_}, {"eta_s", e.seconds},
                              {"unmeasured", e.unmeasured}}).dump().c_str());
    for (const Running& r : running) {
      json j = {{"event", "progress"}, {"job", r.job->name}, {"done", r.done}, {"total", r.total},
                {"unit", r.unit}, {"rate", rate(r)}, {"eta_s", eta(r)}};
      std::printf("%s\n", j.dump().c_str());
    }
    std::fflush(stdout);
    return;
  }
  if (mode_ == OutputMode::kQuiet) return;
  if (mode_ == OutputMode::kPlain) {
    if (t - last_ < 10.0) return;
    last_ = t;
    std::fprintf(stderr, "[%s]\n", overall(running, finished, t).c_str());
    for (const Running& r : running) std::fprintf(stderr, "  %s\n", line(r).c_str());
    return;
  }
  if (t - last_ < 0.25) return;
  last_ = t;
  clear();
  std::fprintf(stderr, "[%s]\n", overall(running, finished, t).c_str());
  for (const Running& r : running) std::fprintf(stderr, "  %s\n", line(r).c_str());
  drawn_ = running.size() + 1;
}

void Display::clear() {
  if (mode_ != OutputMode::kTty) return;
  for (size_t i = 0; i < drawn_; ++i) std::fprintf(stderr, "\x1b[1A\x1b[2K");
  drawn_ = 0;
}

std::vector<const Job*> jobs_to_run(const Graph& graph, const ArtifactStore& store, Display& display,
                                    RunSummary& summary, std::map<std::string, Status>& finished) {
  std::vector<const Job*> pending;
  for (const Job& job : graph.jobs()) {
    std::string problem;
    switch (store.check(job, &problem)) {
      case ArtifactStore::State::kComplete:
        finished[job.name] = Status::kReused;
        summary.outcomes.push_back({job.name, job.stage, Status::kReused, 0.0, ""});
        display.event("reused", job);
        break;
      case ArtifactStore::State::kDamaged:
        display.event("damaged", job, problem + "; rebuilding");
        fs::remove_all(store.dir(job));
        pending.push_back(&job);
        break;
      case ArtifactStore::State::kMissing:
        pending.push_back(&job);
        break;
    }
  }
  return pending;
}

Readiness readiness(const Job& job, const std::map<std::string, Status>& finished) {
  bool ready = true;
  for (const std::string& in : job.inputs) {
    auto s = finished.find(in);
    if (s == finished.end()) ready = false;
    else if (s->second == Status::kFailed || s->second == Status::kSkipped) return Readiness::kBlocked;
  }
  return ready ? Readiness::kReady : Readiness::kWaiting;
}

}  // namespace runner
