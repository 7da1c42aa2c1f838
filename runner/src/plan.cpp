#include "plan.h"

#include <stdexcept>

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A scene enters a job by name, path (relative to the manifest) and content hash.
json scene_ref(const Manifest& m, const std::string& name) {
  const fs::path rel = fs::path(m.get<std::string>("scenes.dir")) / (name + ".toml");
  const fs::path file = m.dir() / rel;
  if (!fs::is_regular_file(file)) {
    throw ManifestError({m.file().string() + ": scenes.use: no scene file " + file.string()});
  }
  return {{"name", name}, {"file", rel.lexically_normal().string()}, {"sha256", sha256_file(file)}};
}

}  // namespace

Graph plan(const Manifest& m) {
  Graph g;
  const int64_t seed = m.get<int64_t>("run.seed");
  const auto scenes = m.get<std::vector<std::string>>("scenes.use");
  std::vector<std::string> sim_jobs;

  if (m.get<int>("sim.episodes") > 0) {
    for (const std::string& scene : scenes) {
      for (int mode : m.get<std::vector<int>>("sim.human_modes")) {
        Job job;
        job.stage = "sim";
        job.name = "sim/" + scene + "/mode" + std::to_string(mode);
        job.params = {{"seed", seed},
                      {"scene", scene_ref(m, scene)},
                      {"human_mode", mode},
                      {"episodes", m.get<int>("sim.episodes")},
                      {"max_steps", m.get<int>("sim.max_steps")},
                      {"camera_hfov_deg", m.get<double>("sim.camera_hfov_deg")},
                      {"depth_every", m.get<int>("sim.depth_every")},
                      {"dataset_every", m.get<int>("sim.dataset_every")}};
        sim_jobs.push_back(g.add(std::move(job)).name);
      }
    }
  }
  if (m.get<int>("vae.steps") > 0) {
    if (sim_jobs.empty() || m.get<int>("sim.dataset_every") == 0) {
      throw ManifestError({m.file().string() + ": vae.steps: the vae stage needs sim episodes with a dataset "
                           "(sim.episodes > 0 and sim.dataset_every > 0)"});
    }
    Job job;
    job.stage = "vae";
    job.name = "vae/fov" + json(m.get<double>("sim.camera_hfov_deg")).dump();
    job.params = m.subtree("vae");
    job.params["seed"] = seed;
    job.inputs = sim_jobs;
    g.add(std::move(job));
  }
  return g;
}

}  // namespace runner
