// The `vae` stage: the beta-VAE (paper Sec. III-B) trained on the depth
// frames of its input jobs' datasets, with dropout noise against the clean
// frame. Outputs: vae.ckpt, training.csv, training.mcap (the /training topic),
// reconstruction.png (clean, noisy, reconstructed rows) and metrics.json.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/hash.h"
#include "dataset.h"
#include "engine/graph.h"
#include "images.h"
#include "learn/vae.h"
#include "logs/episode.h"
#include "engine/stage.h"
#include "job_names.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Frames as network columns, as the VAE's depth input.
learn::MatF columns(const std::vector<const DatasetFrame*>& frames, size_t begin, size_t end,
                    const learn::VaeConfig& config) {
  const int pixels = config.width * config.height;
  learn::MatF m(pixels, int(end - begin));
  std::vector<float> depth(static_cast<size_t>(pixels));
  for (size_t i = begin; i < end; ++i) {
    const auto& mm = frames[i]->depth_mm;
    for (int p = 0; p < pixels; ++p) depth[size_t(p)] = float(mm[size_t(p)]) * 0.001f;
    learn::depth_input(config, depth, std::span<float>(m.col(int(i - begin)).data(), size_t(pixels)));
  }
  return m;
}

const settings::Fields<VaeSettings>& vae_fields() {
  using settings::field;
  using V = VaeSettings;
  using C = learn::VaeConfig;
  static const settings::Fields<V> f = {
      field("steps", &V::steps, "beta-VAE training steps on the sim datasets (0: no vae stage)", 0, 10000000),
      field("batch", &V::batch, "frames per training step", 1, 4096),
      field("lr", &V::config, &C::lr, "Adam learning rate", 1e-7, 1.0),
      field("beta", &V::config, &C::beta, "weight of the KL term (paper Table I: 3)", 0.0, 100.0),
      field("latent", &V::config, &C::latent, "latent size (paper: 32)", 1, 1024),
      field("dropout", &V::dropout, "pixel dropout of the noisy training input (paper: 5 %)", 0.0, 1.0),
      field("range_m", &V::config, &C::range_m, "depth normalization range (paper: 6 m)", 0.1, 100.0),
      field("inverse_depth", &V::config, &C::inverse_depth,
            "depth input (1/near_m - 1/d) / (1/near_m - 1/range_m), finer near the camera (default: d / range_m)")
          .omitted_at_default(),
      field("near_m", &V::config, &C::near_m, "depth that the inverse depth input reads as 0", 0.01, 10.0)
          .omitted_at_default(),
  };
  return f;
}

// What a person checks: clean, noisy and reconstructed frames, one row each.
void write_reconstruction(const fs::path& file, learn::BetaVae& vae, const learn::MatF& clean,
                          const learn::MatF& noisy) {
  const learn::VaeConfig& config = vae.config();
  const int shown = std::min(6, int(clean.cols())), pixels = vae.frame_size();
  const learn::MatF recon = vae.reconstruct(noisy.leftCols(shown));
  std::vector<std::vector<float>> tiles;
  for (const learn::MatF* m : {&clean, &noisy, &recon}) {
    for (int c = 0; c < shown; ++c) {
      std::vector<float> t(static_cast<size_t>(pixels));
      for (int i = 0; i < pixels; ++i) t[size_t(i)] = learn::depth_of_input(config, (*m)(i, c));
      tiles.push_back(std::move(t));
    }
  }
  write_file_atomic(file, encode_png(depth_mosaic(tiles, config.width, config.height, float(config.range_m), shown)));
}

// A vae job's settings from its parameters (the vae.* keys and the seed).
VaeSettings vae_settings_from_params(const json& p) {
  VaeSettings v;
  settings::read_params(p, vae_fields(), v);
  v.config.seed = p.at("seed").get<uint64_t>();
  return v;
}

}  // namespace

void vae_keys(Schema& schema) { settings::append_keys(schema, "vae", vae_fields()); }
void read_vae_settings(const Manifest& m, VaeSettings& s) { settings::read(m, "vae", vae_fields(), s); }

std::unique_ptr<learn::BetaVae> load_vae(const fs::path& vae_dir) {
  const VaeSettings v = vae_settings_from_params(json::parse(read_file(vae_dir / "meta.json")).at("params"));
  auto vae = std::make_unique<learn::BetaVae>(v.config);
  vae->load(vae_dir / "vae.ckpt");
  return vae;
}

void run_vae_stage(StageContext& ctx) {
  const VaeSettings v = vae_settings_from_params(ctx.job.params);
  const learn::VaeConfig& config = v.config;
  const int steps = v.steps, batch = v.batch;
  const double dropout = v.dropout;

  // Every input dataset, in input-name order.
  std::vector<Dataset> sets;
  for (const auto& [name, dir] : ctx.inputs) {
    if (fs::exists(dir / "dataset.bin")) sets.push_back(read_dataset(dir / "dataset.bin"));
  }
  std::vector<const DatasetFrame*> frames;
  for (const Dataset& d : sets) {
    if (int(d.width) != config.width || int(d.height) != config.height) {
      throw std::runtime_error("dataset frames are " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                               ", the VAE wants " + std::to_string(config.width) + "x" +
                               std::to_string(config.height));
    }
    for (const auto& f : d.frames) frames.push_back(&f);
  }
  if (frames.size() < 8) throw std::runtime_error("too few frames for the VAE: " + std::to_string(frames.size()));

  // A fixed, seeded split: every tenth frame (in a shuffled order) is held out.
  common::Rng split_rng(config.seed, "vae/split");
  for (size_t i = frames.size() - 1; i > 0; --i) std::swap(frames[i], frames[split_rng.below(i + 1)]);
  const size_t holdout = std::max<size_t>(1, frames.size() / 10);
  std::vector<const DatasetFrame*> val(frames.begin(), frames.begin() + long(holdout));
  std::vector<const DatasetFrame*> train(frames.begin() + long(holdout), frames.end());

  learn::BetaVae vae(config);
  common::Rng batch_rng(config.seed, "vae/batches"), noise_rng(config.seed, "vae/dropout");
  const learn::MatF val_clean = columns(val, 0, std::min<size_t>(val.size(), 256), config);
  const learn::MatF val_noisy = learn::add_dropout(val_clean, dropout, noise_rng);

  std::string csv = "step,loss,reconstruction,kl,val_loss\n";
  logs::Writer writer(ctx.out_dir / "training.mcap");
  logs::episode::EpisodeLog log(writer);
  ctx.progress.start("steps", steps);
  std::vector<const DatasetFrame*> picked(static_cast<size_t>(batch));
  learn::VaeTrainStats last;
  for (int step = 1; step <= steps; ++step) {
    for (auto& f : picked) f = train[batch_rng.below(train.size())];
    const learn::MatF clean = columns(picked, 0, picked.size(), config);
    const learn::MatF noisy = learn::add_dropout(clean, dropout, noise_rng);
    last = vae.train_step(noisy, clean);
    const bool report = step % 50 == 0 || step == steps;
    double val_loss = NAN;
    if (report) val_loss = vae.evaluate(val_noisy, val_clean).loss;
    if (report) {
      char row[160];
      std::snprintf(row, sizeof row, "%d,%.9g,%.9g,%.9g,%.9g\n", step, last.loss, last.reconstruction, last.kl, val_loss);
      csv += row;
      const uint64_t t = uint64_t(step) * 1000000ull;  // one "millisecond" a step: a monotone axis
      log.training(t, {"vae", "loss", uint64_t(step), last.loss});
      log.training(t + 1, {"vae", "val_loss", uint64_t(step), val_loss});
    }
    ctx.progress.update(step);
  }
  writer.close();
  vae.save(ctx.out_dir / "vae.ckpt");
  write_file_atomic(ctx.out_dir / "training.csv", csv);

  write_reconstruction(ctx.out_dir / "reconstruction.png", vae, val_clean, val_noisy);
  const learn::VaeTrainStats val_stats = vae.evaluate(val_noisy, val_clean);
  // How much the VAE filters the noise: reconstruction error against the
  // clean frame, versus the noisy frame's own error.
  const double noisy_error = double((val_noisy - val_clean).squaredNorm()) / double(val_clean.cols());
  const json metrics = {{"train_frames", train.size()},
                        {"holdout_frames", val.size()},
                        {"final_train_loss", last.loss},
                        {"holdout_loss", val_stats.loss},
                        {"holdout_reconstruction", val_stats.reconstruction},
                        {"holdout_kl", val_stats.kl},
                        {"noisy_input_error", noisy_error},
                        {"weight_hash", common::to_hex(vae.weight_hash())}};
  write_file_atomic(ctx.out_dir / "metrics.json", metrics.dump(2) + "\n");
  std::printf("vae: %zu training frames, holdout loss %.4f (reconstruction %.4f vs noisy input %.4f)\n",
              train.size(), val_stats.loss, val_stats.reconstruction, noisy_error);
  ctx.progress.finish();
}

// One VAE per field of view, on that camera's sim datasets.
void plan_vae(Planner& p, const DataSource& source) {
  const VaeSettings& v = p.s.vae;
  if (v.steps == 0) return;
  if (p.sim_jobs[source].empty() || p.s.sim.dataset_every == 0) {
    throw ManifestError({p.m.file().string() + ": " + settings::key_of("vae", vae_fields(), &VaeSettings::steps) +
                         ": the vae stage needs sim episodes with a dataset "
                         "(sim.episodes > 0 and sim.dataset_every > 0)"});
  }
  if (v.config.inverse_depth && v.config.near_m >= v.config.range_m) {
    throw ManifestError({p.m.file().string() + ": " + settings::key_of("vae", vae_fields(), &VaeSettings::config,
                                                                        &learn::VaeConfig::near_m) +
                         ": the inverse depth input needs near_m below range_m (" + std::to_string(v.config.near_m) +
                         " m against " + std::to_string(v.config.range_m) + " m)"});
  }
  Job job;
  job.stage = "vae";
  job.name = "vae/" + job_names::fov_tag(source.fov);
  if (!source.scene_set.empty()) job.name += "/" + job_names::scene_set_tag(source.scene_set);
  settings::write_params(v, vae_fields(), job.params);
  job.params["seed"] = p.seed;
  job.inputs = p.sim_jobs[source];
  p.vae_jobs[source] = p.g.add(std::move(job)).name;
}

}  // namespace runner
