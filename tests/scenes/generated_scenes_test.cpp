// The committed generated scenes (issue 37 item 4): experiments/generated-scenes/
// (the generated arm's training scenes) and experiments/heldout-scenes/generated/
// (held-out, another seed) are what `runner scenes generate` writes from
// experiments/scene-specs/home.toml, byte for byte, and nothing more; their
// job keys hash these bytes, so a generator change that moves them shows here.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "world2d/scene_generator.h"

namespace {

namespace fs = std::filesystem;

const fs::path kExperiments = fs::path(PERNAV_SOURCE_DIR) / "experiments";

std::map<std::string, std::string> files(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::ifstream f(e.path(), std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    m[e.path().filename().string()] = s.str();
  }
  return m;
}

struct CommittedSet {
  const char* folder;  // under experiments/
  uint64_t seed;
  int count;
};

// Named by its folder, so that the discovered test names stay the same from build to build.
void PrintTo(const CommittedSet& set, std::ostream* os) { *os << set.folder; }

class GeneratedScenes : public ::testing::TestWithParam<CommittedSet> {};

TEST_P(GeneratedScenes, RegeneratingGivesTheCommittedBytes) {
  const CommittedSet& set = GetParam();
  const fs::path out = fs::temp_directory_path() / ("pernav-generated-" + std::to_string(::getpid()) + "-" +
                                                    std::to_string(set.seed));
  fs::remove_all(out);
  world2d::generate_scenes(world2d::load_scene_spec((kExperiments / "scene-specs/home.toml").string()), set.seed,
                           set.count, out.string());
  const auto made = files(out), committed = files(kExperiments / set.folder);
  fs::remove_all(out);
  ASSERT_EQ(made.size(), committed.size()) << set.folder;
  for (const auto& [name, bytes] : committed) {
    ASSERT_TRUE(made.count(name)) << set.folder << "/" << name << " is not what the generator writes";
    EXPECT_EQ(made.at(name), bytes) << set.folder << "/" << name;
  }
}

INSTANTIATE_TEST_SUITE_P(Committed, GeneratedScenes,
                         ::testing::Values(CommittedSet{"generated-scenes/home_s1", 1, 24},
                                           CommittedSet{"heldout-scenes/generated", 2, 8}),
                         [](const auto& info) { return "seed" + std::to_string(info.param.seed); });

TEST(GeneratedScenesSets, NoHeldOutSceneIsATrainingScene) {
  const auto training = files(kExperiments / "generated-scenes/home_s1");
  for (const auto& [name, bytes] : files(kExperiments / "heldout-scenes/generated")) {
    EXPECT_FALSE(training.count(name)) << name;
    for (const auto& [other, theirs] : training) EXPECT_NE(bytes, theirs) << name << " is " << other;
  }
}

}  // namespace
