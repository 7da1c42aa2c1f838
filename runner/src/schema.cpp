// Every manifest key the runner understands: its type, default and meaning.
// runner/README.md's key table is printed from this list (`runner keys`), and
// a test checks that the README names every key.
#include "manifest.h"

namespace runner {
using nlohmann::json;

const std::vector<KeySpec>& manifest_schema() {
  using K = KeyType;
  static const std::vector<KeySpec> schema = {
      {"run.name", K::kString, "run", "name of the run; the run folder is runs/NAME unless --out is given"},
      {"run.seed", K::kInt, 1, "master seed; every random stream is derived from it", 0, 4294967295.0},

      {"scenes.dir", K::kString, "scenes", "folder of scene files, relative to the manifest", {}, {}, {}, true},
      {"scenes.use", K::kStringList, json::array({"living_room"}), "scene names (file stems) this run uses"},

      {"sim.episodes", K::kInt, 0, "episodes per scene and human mode with the scripted controller (0: no sim stage)",
       0, 100000},
      {"sim.human_modes", K::kIntList, json::array({1, 2, 3, 4}), "human behaviour modes (paper IV-C: 1-4)", 1, 4},
      {"sim.max_steps", K::kInt, 150, "N_ep, steps per episode at most", 1, 100000},
      {"sim.camera_hfov_deg", K::kFloat, 87.0, "horizontal field of view of the depth camera", 30.0, 170.0},
      {"sim.depth_every", K::kInt, 1, "log every k-th depth frame in the job's MCAP (0: none)", 0, 1000},
      {"sim.dataset_every", K::kInt, 0, "keep every k-th step's frame in the job's dataset.bin (0: no dataset)", 0,
       1000},

      {"vae.steps", K::kInt, 0, "beta-VAE training steps on the sim datasets (0: no vae stage)", 0, 10000000},
      {"vae.batch", K::kInt, 32, "frames per training step", 1, 4096},
      {"vae.lr", K::kFloat, 1e-3, "Adam learning rate", 1e-7, 1.0},
      {"vae.beta", K::kFloat, 3.0, "weight of the KL term (paper Table I: 3)", 0.0, 100.0},
      {"vae.latent", K::kInt, 32, "latent size (paper: 32)", 1, 1024},
      {"vae.dropout", K::kFloat, 0.05, "pixel dropout of the noisy training input (paper: 5 %)", 0.0, 1.0},
      {"vae.range_m", K::kFloat, 6.0, "depth normalization range (paper: 6 m)", 0.1, 100.0},
  };
  return schema;
}

}  // namespace runner
