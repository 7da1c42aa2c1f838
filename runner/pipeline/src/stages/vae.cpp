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

// Frames as network columns, depth normalized by the range.
learn::MatF columns(const std::vector<const DatasetFrame*>& frames, size_t begin, size_t end, int pixels,
                    float range_m) {
  learn::MatF m(pixels, int(end - begin));
  std::vector<float> depth(static_cast<size_t>(pixels));
  for (size_t i = begin; i < end; ++i) {
    const auto& mm = frames[i]->depth_mm;
    for (int p = 0; p < pixels; ++p) depth[size_t(p)] = float(mm[size_t(p)]) * 0.001f;
    learn::normalize_depth(depth, range_m, std::span<float>(m.col(int(i - begin)).data(), size_t(pixels)));
  }
  return m;
}

}  // namespace

void run_vae_stage(StageContext& ctx) {
  const json& p = ctx.job.params;
  learn::VaeConfig config;
  config.seed = p.at("seed").get<uint64_t>();
  config.beta = p.at("beta").get<double>();
  config.lr = p.at("lr").get<double>();
  config.latent = p.at("latent").get<int>();
  const int steps = p.at("steps").get<int>(), batch = p.at("batch").get<int>();
  const double dropout = p.at("dropout").get<double>();
  const float range_m = float(p.at("range_m").get<double>());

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
  const int pixels = vae.frame_size();
  common::Rng batch_rng(config.seed, "vae/batches"), noise_rng(config.seed, "vae/dropout");
  const learn::MatF val_clean = columns(val, 0, std::min<size_t>(val.size(), 256), pixels, range_m);
  const learn::MatF val_noisy = learn::add_dropout(val_clean, dropout, noise_rng);

  std::string csv = "step,loss,reconstruction,kl,val_loss\n";
  logs::Writer writer(ctx.out_dir / "training.mcap");
  logs::episode::EpisodeLog log(writer);
  ctx.progress.start("steps", steps);
  std::vector<const DatasetFrame*> picked(static_cast<size_t>(batch));
  learn::VaeTrainStats last;
  for (int step = 1; step <= steps; ++step) {
    for (auto& f : picked) f = train[batch_rng.below(train.size())];
    const learn::MatF clean = columns(picked, 0, picked.size(), pixels, range_m);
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

  // What a person checks: clean, noisy and reconstructed frames, one row each.
  const int shown = std::min(6, int(val_clean.cols()));
  const learn::MatF recon = vae.reconstruct(val_noisy.leftCols(shown));
  std::vector<std::vector<float>> tiles;
  for (const learn::MatF* m : {&val_clean, &val_noisy, &recon}) {
    for (int c = 0; c < shown; ++c) {
      std::vector<float> t(static_cast<size_t>(pixels));
      for (int i = 0; i < pixels; ++i) t[size_t(i)] = (*m)(i, c) * range_m;
      tiles.push_back(std::move(t));
    }
  }
  write_file_atomic(ctx.out_dir / "reconstruction.png",
                    encode_png(depth_mosaic(tiles, config.width, config.height, range_m, shown)));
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
void plan_vae(Planner& p, double fov) {
  const Manifest& m = p.m;
  if (m.get<int>("vae.steps") == 0) return;
  if (p.sim_jobs[fov].empty() || m.get<int>("sim.dataset_every") == 0) {
    throw ManifestError({m.file().string() + ": vae.steps: the vae stage needs sim episodes with a dataset "
                         "(sim.episodes > 0 and sim.dataset_every > 0)"});
  }
  Job job;
  job.stage = "vae";
  job.name = "vae/" + job_names::fov_tag(fov);
  job.params = m.subtree("vae");
  job.params["seed"] = p.seed;
  job.inputs = p.sim_jobs[fov];
  p.vae_jobs[fov] = p.g.add(std::move(job)).name;
}

}  // namespace runner
