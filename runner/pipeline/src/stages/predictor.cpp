// The `predictor` stage: the LSTM of the paper's Sec. III-B trained on the
// sim datasets. Each recorded step is encoded with the VAE's mean (as the
// controller's state does); a sample is the window of an episode's last
// `history` steps (navstate.h: pose, the action that led there, latent) and
// its target is the next step's pose and latent. "Not seen" enters as the
// state writes it: d_H = -1 m, delta-alpha_H = 0, in inputs and targets alike
// (but see the training split below).
// The model steps 0.1 s ahead, so every step must be recorded
// (sim.dataset_every = 1). Whole episodes are held out for validation.
// Outputs: predictor.ckpt, training.csv, metrics.json.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>

#include "common/hash.h"
#include "dataset.h"
#include "engine/graph.h"
#include "nav.h"
#include "engine/stage.h"
#include "job_names.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const settings::Fields<PredictorSettings>& predictor_fields() {
  using settings::field;
  using P = PredictorSettings;
  using C = learn::PredictorConfig;
  static const settings::Fields<P> f = {
      field("steps", &P::steps,
            "LSTM predictor training steps on the sim datasets (0: no predictor stage unless a controller needs one)",
            0, 10000000),
      field("batch", &P::batch, "windows per training step", 1, 4096),
      field("lr", &P::config, &C::lr, "Adam learning rate", 1e-7, 1.0),
      field("history", &P::config, &C::history, "steps in a window (paper: the last 5)", 1, 100),
      field("hidden", &P::config, &C::hidden, "LSTM units per layer (paper: 64)", 1, 4096),
      field("layers", &P::config, &C::layers, "LSTM layers (paper: 2)", 1, 16),
      field("pose_hidden", &P::config, &C::pose_hidden, "hidden units of the pose head's MLP", 1, 4096),
      field("pose_weight", &P::config, &C::pose_weight,
            "weight of the pose error against the latent NLL (learn/predictor.h: 1 never learns the pose)", 0.0, 1e6),
      field("validation", &P::validation, "share of the recorded episodes held out for validation (at least one)",
            0.0, 0.9),
  };
  return f;
}

// A predictor job's settings: the predictor.* keys, the VAE's latent size and the seed.
PredictorSettings predictor_settings_from_params(const json& p) {
  PredictorSettings s;
  settings::read_params(p, predictor_fields(), s);
  s.config.latent = p.at("latent").get<int>();
  s.config.seed = p.at("seed").get<uint64_t>();
  return s;
}

}  // namespace

void predictor_keys(Schema& schema) { settings::append_keys(schema, "predictor", predictor_fields()); }
void read_predictor_settings(const Manifest& m, PredictorSettings& s) {
  settings::read(m, "predictor", predictor_fields(), s);
}

learn::PredictorConfig predictor_config(const json& p) { return predictor_settings_from_params(p).config; }

std::unique_ptr<learn::Predictor> load_predictor(const fs::path& predictor_dir) {
  auto predictor = std::make_unique<learn::Predictor>(
      predictor_config(json::parse(read_file(predictor_dir / "meta.json")).at("params")));
  predictor->load(predictor_dir / "predictor.ckpt");
  return predictor;
}

namespace {

// Every window of the datasets, one column each.
struct Windows {
  learn::MatF inputs, next_latent, next_pose, last_latent;
  std::vector<int> episode;     // index into the list of (dataset, episode)
  std::vector<uint8_t> tracked;  // the human seen at the last input step and at the target
  std::vector<uint8_t> appears_or_leaves;  // seen at one of them only
};

struct Errors {
  size_t windows = 0;
  double d_model = 0, d_last = 0, a_model = 0, a_last = 0;  // mean squared errors, m^2 and rad^2
  json to_json() const {
    return {{"windows", windows},
            {"d_H_rmse_m", std::sqrt(d_model)},
            {"d_H_rmse_m_last_value", std::sqrt(d_last)},
            {"delta_alpha_H_rmse_rad", std::sqrt(a_model)},
            {"delta_alpha_H_rmse_rad_last_value", std::sqrt(a_last)}};
  }
};

Errors pose_errors(const Windows& w, const std::vector<size_t>& cols, const learn::MatF& pose, bool tracked_only,
                   int last_row) {
  Errors e;
  for (size_t j = 0; j < cols.size(); ++j) {
    const int c = int(cols[j]);
    if (tracked_only && !w.tracked[size_t(c)]) continue;
    ++e.windows;
    const double dm = pose(0, int(j)) - w.next_pose(0, c), am = pose(1, int(j)) - w.next_pose(1, c);
    const double dl = w.inputs(last_row, c) - w.next_pose(0, c), al = w.inputs(last_row + 1, c) - w.next_pose(1, c);
    e.d_model += dm * dm;
    e.a_model += am * am;
    e.d_last += dl * dl;
    e.a_last += al * al;
  }
  if (e.windows > 0) {
    for (double* v : {&e.d_model, &e.d_last, &e.a_model, &e.a_last}) *v /= double(e.windows);
  }
  return e;
}

learn::PredictorBatch gather(const Windows& w, const std::vector<size_t>& cols) {
  learn::PredictorBatch b;
  b.inputs.resize(w.inputs.rows(), long(cols.size()));
  b.next_latent.resize(w.next_latent.rows(), long(cols.size()));
  b.next_pose.resize(2, long(cols.size()));
  for (size_t j = 0; j < cols.size(); ++j) {
    b.inputs.col(long(j)) = w.inputs.col(long(cols[j]));
    b.next_latent.col(long(j)) = w.next_latent.col(long(cols[j]));
    b.next_pose.col(long(j)) = w.next_pose.col(long(cols[j]));
  }
  return b;
}

// Every episode of every input dataset (input-name order), its frames in step order.
struct Episodes {
  std::deque<Dataset> sets;  // stays in place as it grows: episodes point into it
  std::vector<std::vector<const DatasetFrame*>> frames;
};

void read_episodes(const StageContext& ctx, Episodes& out) {
  for (const auto& [name, dir] : ctx.inputs) {
    const fs::path file = dir / "dataset.bin";
    if (!fs::exists(file)) continue;
    out.sets.push_back(read_dataset(file));
    std::map<uint32_t, std::vector<const DatasetFrame*>> by_episode;
    for (const DatasetFrame& f : out.sets.back().frames) by_episode[f.episode].push_back(&f);
    for (auto& [k, frames] : by_episode) {
      for (size_t i = 0; i < frames.size(); ++i) {
        if (frames[i]->step != i) {
          throw std::runtime_error(file.string() + ": episode " + std::to_string(k) + ": frame " + std::to_string(i) +
                                   " is step " + std::to_string(frames[i]->step) +
                                   "; the predictor needs every step of an episode (sim.dataset_every = 1)");
        }
      }
      out.frames.push_back(std::move(frames));
    }
  }
  if (out.frames.size() < 2) {
    throw std::runtime_error("the predictor needs at least two recorded episodes (one held out), its inputs have " +
                             std::to_string(out.frames.size()));
  }
}

// The windows of one episode, from column `col` on; returns the next free column.
size_t add_windows(Windows& w, const std::vector<const DatasetFrame*>& frames, int k, const learn::MatF& latents,
                   const learn::PredictorConfig& config, size_t col) {
  std::deque<std::vector<float>> window;
  for (size_t i = 0; i + 1 < frames.size(); ++i) {
    const DatasetFrame& f = *frames[i];
    const world2d::Action last = i == 0 ? world2d::Action{}
                                        : world2d::from_normalized(frames[i - 1]->a0, frames[i - 1]->a1);
    window.push_back(predictor_step(f.k_H == 1, f.d_H_m, f.delta_alpha_H_rad, last,
                                    std::span<const float>(latents.col(long(i)).data(), size_t(config.latent))));
    if (int(window.size()) > config.history) window.pop_front();
    predictor_input(window, config.history, std::span<float>(w.inputs.col(long(col)).data(), size_t(w.inputs.rows())));
    const DatasetFrame& g = *frames[i + 1];
    const bool seen = g.k_H == 1;
    w.next_pose(0, long(col)) = seen ? g.d_H_m : -1.0f;
    w.next_pose(1, long(col)) = seen ? g.delta_alpha_H_rad : 0.0f;
    w.next_latent.col(long(col)) = latents.col(long(i + 1));
    w.last_latent.col(long(col)) = latents.col(long(i));
    w.episode.push_back(k);
    w.tracked.push_back(f.k_H == 1 && seen);
    w.appears_or_leaves.push_back((f.k_H == 1) != seen);
    ++col;
  }
  return col;
}

// The windows: one per step that has a next step, each episode encoded by the VAE.
Windows make_windows(const Episodes& episodes, learn::BetaVae& vae, const learn::PredictorConfig& config,
                     Progress& progress) {
  size_t n = 0;
  for (const auto& e : episodes.frames) n += e.size() - 1;
  Windows w;
  w.inputs.resize(config.input_size(), long(n));
  w.next_latent.resize(config.latent, long(n));
  w.last_latent.resize(config.latent, long(n));
  w.next_pose.resize(2, long(n));
  const int pixels = vae.frame_size();
  size_t col = 0;
  progress.start("episodes encoded", int64_t(episodes.frames.size()));
  for (size_t k = 0; k < episodes.frames.size(); ++k) {
    const auto& frames = episodes.frames[k];
    learn::MatF depth(pixels, long(frames.size()));
    std::vector<float> depth_m(static_cast<size_t>(pixels));
    for (size_t i = 0; i < frames.size(); ++i) {
      for (int q = 0; q < pixels; ++q) depth_m[size_t(q)] = float(frames[i]->depth_mm[size_t(q)]) * 0.001f;
      learn::depth_input(vae.config(), depth_m, std::span<float>(depth.col(long(i)).data(), size_t(pixels)));
    }
    col = add_windows(w, frames, int(k), vae.encode(depth), config, col);
    progress.update(int64_t(k + 1));
  }
  return w;
}

struct Split {
  size_t episodes = 0, held_episodes = 0;
  std::vector<size_t> train, val;  // window columns
};

// A seeded split by whole episodes: windows of one episode overlap, so
// holding out single windows would measure memory.
Split split_windows(const Windows& w, size_t episodes, double validation, uint64_t seed) {
  std::vector<size_t> order(episodes);
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  common::Rng split_rng(seed, "predictor/split");
  for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[split_rng.below(i + 1)]);
  Split s;
  s.episodes = episodes;
  s.held_episodes = std::clamp<size_t>(size_t(std::lround(validation * double(order.size()))), 1, order.size() - 1);
  std::vector<uint8_t> is_val(episodes, 0);
  for (size_t i = 0; i < s.held_episodes; ++i) is_val[order[i]] = 1;
  // Training leaves out the windows where the human enters or leaves the
  // view: that jump (from or to -1 m) is not predictable from the window, and
  // squared it outweighs the motion of every other window. Validation keeps them.
  for (size_t c = 0; c < w.episode.size(); ++c) {
    if (is_val[size_t(w.episode[c])]) s.val.push_back(c);
    else if (!w.appears_or_leaves[c]) s.train.push_back(c);
  }
  if (s.train.empty() || s.val.empty()) {
    throw std::runtime_error("the predictor's split left no training or no validation window");
  }
  return s;
}

// Trains on random batches of the training windows; training.csv every 50 steps.
learn::PredictorStats train_predictor(StageContext& ctx, learn::Predictor& predictor, const PredictorSettings& ps,
                                      const Windows& w, const Split& split, const learn::PredictorBatch& val_batch) {
  common::Rng batch_rng(ps.config.seed, "predictor/batches");
  std::string csv = "step,loss,latent_nll,pose_sse,val_latent_nll,val_pose_sse\n";
  std::vector<size_t> picked(static_cast<size_t>(ps.batch));
  ctx.progress.start("steps", ps.steps);
  learn::PredictorStats last;
  for (int step = 1; step <= ps.steps; ++step) {
    for (auto& c : picked) c = split.train[batch_rng.below(split.train.size())];
    last = predictor.train_step(gather(w, picked));
    if (step % 50 == 0 || step == ps.steps) {
      const learn::PredictorStats v = predictor.evaluate(val_batch);
      char row[200];
      std::snprintf(row, sizeof row, "%d,%.9g,%.9g,%.9g,%.9g,%.9g\n", step, last.loss, last.latent_nll,
                    last.pose_sse, v.latent_nll, v.pose_sse);
      csv += row;
    }
    ctx.progress.update(step);
  }
  write_file_atomic(ctx.out_dir / "training.csv", csv);
  return last;
}

// metrics.json: validation against the last-value baseline (the pose and latent carried forward).
void write_predictor_metrics(const StageContext& ctx, learn::Predictor& predictor, const PredictorSettings& ps,
                             const Windows& w, const Split& split, const learn::PredictorBatch& val_batch,
                             const learn::PredictorStats& last) {
  const learn::PredictorConfig& config = ps.config;
  const std::vector<size_t>& val = split.val;
  const learn::Prediction pred = predictor.predict(val_batch.inputs);
  const learn::PredictorStats v = predictor.evaluate(val_batch);
  const int last_row = (config.history - 1) * config.step_size();
  const Errors all = pose_errors(w, val, pred.pose, false, last_row);
  const Errors tracked = pose_errors(w, val, pred.pose, true, last_row);
  double latent_mse = 0, latent_mse_last = 0;
  for (size_t j = 0; j < val.size(); ++j) {
    latent_mse += double((pred.latent_mu.col(long(j)) - w.next_latent.col(long(val[j]))).squaredNorm());
    latent_mse_last += double((w.last_latent.col(long(val[j])) - w.next_latent.col(long(val[j]))).squaredNorm());
  }
  latent_mse /= double(val.size());
  latent_mse_last /= double(val.size());
  const json metrics = {{"episodes", split.episodes},
                        {"validation_episodes", split.held_episodes},
                        {"train_windows", split.train.size()},
                        {"validation_windows", val.size()},
                        {"sequences_trained", int64_t(ps.steps) * ps.batch},
                        {"validation_all", all.to_json()},
                        {"validation_tracked", tracked.to_json()},
                        {"validation_latent_nll", v.latent_nll},
                        {"validation_latent_sse", latent_mse},
                        {"validation_latent_sse_last_value", latent_mse_last},
                        {"final_train_loss", last.loss},
                        {"weight_hash", common::to_hex(predictor.weight_hash())}};
  write_file_atomic(ctx.out_dir / "metrics.json", metrics.dump(2) + "\n");
  std::printf("predictor: %zu training windows; validation d_H RMSE %.4f m (last value %.4f), tracked %.4f m "
              "(last value %.4f, %zu windows), latent NLL %.2f\n",
              split.train.size(), std::sqrt(all.d_model), std::sqrt(all.d_last), std::sqrt(tracked.d_model),
              std::sqrt(tracked.d_last), tracked.windows, v.latent_nll);
}

}  // namespace

void run_predictor_stage(StageContext& ctx) {
  const PredictorSettings ps = predictor_settings_from_params(ctx.job.params);
  const fs::path vae_dir = ctx.input_of("vae");
  std::unique_ptr<learn::BetaVae> vae = load_vae(vae_dir);
  if (vae->config().latent != ps.config.latent) {
    throw std::runtime_error(vae_dir.string() + ": the VAE's latent size " + std::to_string(vae->config().latent) +
                             " is not the predictor's " + std::to_string(ps.config.latent));
  }
  Episodes episodes;
  read_episodes(ctx, episodes);
  const Windows w = make_windows(episodes, *vae, ps.config, ctx.progress);
  const Split split = split_windows(w, episodes.frames.size(), ps.validation, ps.config.seed);
  const learn::PredictorBatch val_batch = gather(w, split.val);
  learn::Predictor predictor(ps.config);
  const learn::PredictorStats last = train_predictor(ctx, predictor, ps, w, split, val_batch);
  predictor.save(ctx.out_dir / "predictor.ckpt");
  write_predictor_metrics(ctx, predictor, ps, w, split, val_batch, last);
  ctx.progress.finish();
}

// A predictor per field of view that an S-LSTM controller (LSTM-HP) uses, or
// of sim.camera_hfov_deg when predictor.steps asks for one.
void plan_predictor(Planner& p, const DataSource& source) {
  const PredictorSettings& pred = p.s.predictor;
  const auto predicts_here = [&](const std::string& c) { return p.predicts(c) && p.own_source(c) == source; };
  const bool needed = (source == p.sources.front() && pred.steps > 0) ||
                      std::any_of(p.controllers.begin(), p.controllers.end(), predicts_here);
  if (!needed) return;
  const std::string steps_key = settings::key_of("predictor", predictor_fields(), &PredictorSettings::steps);
  if (pred.steps == 0) {
    const std::string c = *std::find_if(p.controllers.begin(), p.controllers.end(),
                                        [&](const std::string& name) { return p.predicts(name); });
    throw p.error_at(settings::key_of("controllers." + c, controller_fields(), &ControllerSettings::predictor),
                     "the controller needs a trained predictor (" + steps_key + " > 0)");
  }
  if (!p.vae_jobs.count(source)) {
    throw ManifestError({p.m.file().string() + ": " + steps_key + ": the predictor stage needs the vae stage "
                         "(vae.steps > 0)"});
  }
  if (p.s.sim.dataset_every != 1) {
    throw ManifestError({p.m.file().string() + ": sim.dataset_every: the predictor predicts the next control step, "
                         "so it needs every step recorded (sim.dataset_every = 1)"});
  }
  Job job;
  job.stage = "predictor";
  job.name = "predictor/" + job_names::fov_tag(source.fov);
  if (!source.scene_set.empty()) job.name += "/" + job_names::scene_set_tag(source.scene_set);
  settings::write_params(pred, predictor_fields(), job.params);
  job.params["seed"] = p.seed;
  job.params["latent"] = p.s.vae.config.latent;
  job.inputs = p.sim_jobs[source];
  job.inputs.insert(job.inputs.begin(), p.vae_jobs.at(source));
  p.predictor_jobs[source] = p.g.add(std::move(job)).name;
}

}  // namespace runner
