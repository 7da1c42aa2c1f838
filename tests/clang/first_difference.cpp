// ci_first_difference CLANG_RUN GXX_RUN GOLDEN: for a ci run (by the clang++
// build) that does not match its golden file, names the first artifact in
// graph order (index.json's order) whose content hash differs from the golden
// file's, then compares its outputs with the same artifact of the g++ run
// (same job key, same folder) and names the first file whose SHA-256 differs.
// Exit 1 when it names a difference, 0 when it finds none, 2 on errors.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace {

ordered_json read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error(p.string() + ": cannot be read");
  std::stringstream s;
  s << in.rdbuf();
  return ordered_json::parse(s.str());
}

std::string hash_of(const ordered_json& outputs, const std::string& file) {
  return outputs.contains(file) ? outputs.at(file).get<std::string>() : std::string("(no such file)");
}

int first_difference(const fs::path& clang_run, const fs::path& gxx_run, const fs::path& golden_file) {
  const ordered_json golden = read_json(golden_file).at("artifacts");
  const ordered_json jobs = read_json(clang_run / "index.json").at("jobs");
  for (const auto& [name, job] : jobs.items()) {
    const std::string artifact = job.at("artifact").get<std::string>();
    const ordered_json meta = read_json(clang_run / artifact / "meta.json");
    const std::string hash = meta.at("content_hash").get<std::string>();
    if (golden.contains(name) && golden.at(name).get<std::string>() == hash) continue;

    std::printf("first artifact that differs from %s (graph order): %s (%s), content %s, golden %s\n",
                golden_file.filename().c_str(), name.c_str(), artifact.c_str(), hash.c_str(),
                golden.contains(name) ? golden.at(name).get<std::string>().c_str() : "(not in the golden file)");
    const fs::path gxx_meta_path = gxx_run / artifact / "meta.json";
    if (!fs::exists(gxx_meta_path)) {
      std::printf("the g++ run %s has no %s: run the ci manifest with the g++ build (test ci_manifest_run) to "
                  "name the first differing file\n", gxx_run.c_str(), artifact.c_str());
      return 1;
    }
    const ordered_json gxx_meta = read_json(gxx_meta_path);
    if (gxx_meta.at("content_hash").get<std::string>() == hash) {
      std::printf("clang++ and g++ agree on %s: both differ from %s, so the golden file is out of date, "
                  "not the compilers in disagreement\n", name.c_str(), golden_file.c_str());
      return 1;
    }
    const ordered_json& a = meta.at("outputs");
    const ordered_json& b = gxx_meta.at("outputs");
    std::set<std::string> files;
    for (const auto& [file, h] : a.items()) files.insert(file);
    for (const auto& [file, h] : b.items()) files.insert(file);
    int differ = 0;
    std::string first;
    for (const std::string& file : files) {
      if (hash_of(a, file) == hash_of(b, file)) continue;
      if (differ++ == 0) first = file;
    }
    if (first.empty()) {
      std::printf("clang++ and g++ differ on %s only in meta.json's content hash: the files are the same\n", name.c_str());
      return 1;
    }
    std::printf("clang++ and g++ disagree: artifact %s (%s), first differing file %s: clang++ sha256 %s, "
                "g++ sha256 %s (%d of %zu files differ)\n",
                name.c_str(), artifact.c_str(), first.c_str(), hash_of(a, first).c_str(), hash_of(b, first).c_str(),
                differ, files.size());
    return 1;
  }
  std::printf("every artifact of %s matches %s\n", clang_run.c_str(), golden_file.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: ci_first_difference CLANG_RUN GXX_RUN GOLDEN\n");
    return 2;
  }
  try {
    return first_difference(argv[1], argv[2], argv[3]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ci_first_difference: %s\n", e.what());
    return 2;
  }
}
