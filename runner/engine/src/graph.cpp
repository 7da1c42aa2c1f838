#include "engine/graph.h"

#include <algorithm>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "common/hash.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

Graph::Graph(std::map<std::string, int> stage_versions) : stage_versions_(std::move(stage_versions)) {}

const Job& Graph::add(Job job) {
  if (by_name_.count(job.name)) throw std::logic_error("job name repeats: " + job.name);
  const auto version = stage_versions_.find(job.stage);
  if (version == stage_versions_.end()) throw std::logic_error("job " + job.name + ": unknown stage kind " + job.stage);
  job.version = version->second;
  common::Sha256 h;
  h.update("pernav-job\n").update(job.stage).update("\n");
  h.update(std::to_string(job.version)).update("\n");
  h.update(job.params.dump()).update("\n");
  for (const std::string& in : job.inputs) {
    const Job* dep = find(in);
    if (!dep) throw std::logic_error("job " + job.name + " reads unknown job " + in);
    h.update(in).update("=").update(dep->key).update("\n");
  }
  job.key = h.hex_digest();
  by_name_[job.name] = jobs_.size();
  jobs_.push_back(std::move(job));
  return jobs_.back();
}

const Job& Graph::at(const std::string& name) const {
  const Job* j = find(name);
  if (!j) throw std::out_of_range("no job named " + name);
  return *j;
}

const Job* Graph::find(const std::string& name) const {
  auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : &jobs_[it->second];
}

Graph Graph::needed_by(const std::vector<std::string>& targets) const {
  std::set<std::string> needed;
  std::vector<std::string> todo = targets;
  while (!todo.empty()) {
    const std::string name = todo.back();
    todo.pop_back();
    if (!needed.insert(name).second) continue;
    for (const std::string& in : at(name).inputs) todo.push_back(in);
  }
  Graph g(stage_versions_);
  for (const Job& job : jobs_) {
    if (needed.count(job.name)) g.add(job);
  }
  return g;
}

ArtifactStore::ArtifactStore(fs::path run_dir) : run_dir_(std::move(run_dir)) {}

fs::path ArtifactStore::dir(const Job& job) const {
  return run_dir_ / "artifacts" / job.stage / job.key.substr(0, 16);
}
fs::path ArtifactStore::job_file(const Job& job) const {
  return run_dir_ / "jobs" / (job.key.substr(0, 16) + ".json");
}
fs::path ArtifactStore::log_file(const Job& job) const {
  return run_dir_ / "logs" / (job.key.substr(0, 16) + ".log");
}

ArtifactStore::State ArtifactStore::check(const Job& job, std::string* problem) const {
  const fs::path d = dir(job);
  if (!fs::exists(d)) return State::kMissing;
  auto damaged = [&](const std::string& what) {
    if (problem) *problem = d.string() + ": " + what;
    return State::kDamaged;
  };
  json meta;
  try {
    meta = json::parse(read_file(d / "meta.json"));
  } catch (const std::exception& e) {
    return damaged(std::string("meta.json unreadable: ") + e.what());
  }
  if (meta.value("key", "") != job.key) return damaged("meta.json names another key");
  if (!meta.contains("outputs") || !meta["outputs"].is_object()) return damaged("meta.json has no outputs");
  for (const auto& [file, hash] : meta["outputs"].items()) {
    const fs::path f = d / file;
    if (!fs::is_regular_file(f)) return damaged(file + " is missing");
    if (sha256_file(f) != hash.get<std::string>()) return damaged(file + " does not match its hash");
  }
  return State::kComplete;
}

std::string ArtifactStore::content_hash(const Job& job) const {
  return json::parse(read_file(dir(job) / "meta.json")).at("content_hash").get<std::string>();
}

void write_file_atomic(const fs::path& path, const std::string& text) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  const fs::path tmp = path.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(text.data(), std::streamsize(text.size()));
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

ArtifactFiles hash_artifact_files(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string rel = fs::relative(entry.path(), dir).string();
    if (rel == "meta.json") continue;
    files.emplace_back(rel, sha256_file(entry.path()));
  }
  std::sort(files.begin(), files.end());
  common::Sha256 content;
  ArtifactFiles out;
  for (const auto& [rel, hash] : files) {
    content.update(rel).update("\0", 1).update(hash).update("\n");
    out.outputs[rel] = hash;
  }
  out.content_hash = content.hex_digest();
  return out;
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string sha256_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  common::Sha256 h;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    h.update(buf.data(), size_t(in.gcount()));
  }
  return h.hex_digest();
}

}  // namespace runner
