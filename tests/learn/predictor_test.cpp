// The LSTM predictor must learn: a human moving at constant velocity is
// predicted better than by its last pose; it resumes exactly; its hash is golden.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/hash.h"
#include "learn/checkpoint.h"
#include "learn/predictor.h"

namespace {

using learn::MatF;

// Sequences of (d_H, delta-alpha_H) moving at a constant per-step velocity,
// with a constant action and a latent that drifts linearly too.
learn::PredictorBatch constant_velocity_batch(const learn::PredictorConfig& c, int n, common::Rng& rng) {
  learn::PredictorBatch b;
  b.inputs.resize(c.input_size(), n);
  b.next_latent.resize(c.latent, n);
  b.next_pose.resize(2, n);
  for (int j = 0; j < n; ++j) {
    const float d0 = float(rng.uniform(1.0, 5.0)), a0 = float(rng.uniform(-0.7, 0.7));
    const float vd = float(rng.uniform(-0.15, 0.15)), va = float(rng.uniform(-0.08, 0.08));
    const float av = float(rng.uniform(-1, 1)), aw = float(rng.uniform(-1, 1));
    std::vector<float> l0(size_t(c.latent)), lv(size_t(c.latent));
    for (int i = 0; i < c.latent; ++i) {
      l0[size_t(i)] = float(rng.normal());
      lv[size_t(i)] = float(rng.normal(0.0, 0.1));
    }
    for (int t = 0; t <= c.history; ++t) {
      const float d = d0 + vd * float(t), a = a0 + va * float(t);
      if (t == c.history) {
        b.next_pose(0, j) = d;
        b.next_pose(1, j) = a;
        for (int i = 0; i < c.latent; ++i) b.next_latent(i, j) = l0[size_t(i)] + lv[size_t(i)] * float(t);
        break;
      }
      float* step = b.inputs.col(j).data() + t * c.step_size();
      step[0] = d;
      step[1] = a;
      step[2] = av;
      step[3] = aw;
      for (int i = 0; i < c.latent; ++i) step[4 + i] = l0[size_t(i)] + lv[size_t(i)] * float(t);
    }
  }
  return b;
}

TEST(Predictor, BeatsTheLastValueBaselineOnConstantVelocity) {
  learn::PredictorConfig c;
  c.seed = 4;
  learn::Predictor p(c);
  common::Rng rng(4, "test.predictor.data");
  const learn::PredictorBatch test = constant_velocity_batch(c, 512, rng);
  const learn::PredictorStats before = p.evaluate(test);
  for (int k = 0; k < 1500; ++k) p.train_step(constant_velocity_batch(c, 64, rng));
  const learn::Prediction pred = p.predict(test.inputs);
  // Last-value baseline: the pose and latent at step t.
  const int last = (c.history - 1) * c.step_size();
  const MatF last_pose = test.inputs.middleRows(last, 2);
  const MatF last_latent = test.inputs.middleRows(last + 4, c.latent);
  const double pose_model = double((pred.pose - test.next_pose).squaredNorm()) / test.next_pose.cols();
  const double pose_last = double((last_pose - test.next_pose).squaredNorm()) / test.next_pose.cols();
  const double latent_model = double((pred.latent_mu - test.next_latent).squaredNorm()) / test.next_latent.cols();
  const double latent_last = double((last_latent - test.next_latent).squaredNorm()) / test.next_latent.cols();
  const learn::PredictorStats after = p.evaluate(test);
  std::printf("pose SSE: model %.5f vs last value %.5f; latent SSE: model %.4f vs last value %.4f; "
              "NLL %.2f -> %.2f\n",
              pose_model, pose_last, latent_model, latent_last, before.latent_nll, after.latent_nll);
  EXPECT_LT(pose_model, 0.25 * pose_last);
  EXPECT_LT(latent_model, latent_last);
  EXPECT_LT(after.latent_nll, before.latent_nll);
  // A confident model: the predicted variance shrank from the initial ~1.
  EXPECT_LT(pred.latent_logvar.mean(), -1.0f);
}

TEST(Predictor, ResumeFromCheckpointIsBitIdentical) {
  learn::PredictorConfig c;
  c.seed = 8;
  common::Rng data_rng(8, "test.predictor.resume");
  std::vector<learn::PredictorBatch> batches;
  for (int k = 0; k < 10; ++k) batches.push_back(constant_velocity_batch(c, 16, data_rng));
  learn::Predictor full(c);
  for (const auto& b : batches) full.train_step(b);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("pernav_learn_pred_" + std::to_string(::getpid()) + ".ckpt");
  {
    learn::Predictor first(c);
    for (int k = 0; k < 6; ++k) first.train_step(batches[size_t(k)]);
    first.save(path);
  }
  learn::PredictorConfig other = c;
  other.seed = 77;
  learn::Predictor resumed(other);
  resumed.load(path);
  for (int k = 6; k < 10; ++k) resumed.train_step(batches[size_t(k)]);
  std::filesystem::remove(path);
  EXPECT_EQ(resumed.state_hash(), full.state_hash());
  const learn::Prediction a = resumed.predict(batches[0].inputs), b = full.predict(batches[0].inputs);
  EXPECT_EQ(a.pose, b.pose);
  EXPECT_EQ(a.latent_mu, b.latent_mu);
}

TEST(Predictor, GoldenWeightHash) {
  learn::PredictorConfig c;
  c.seed = 2023;
  learn::Predictor p(c);
  common::Rng rng(2023, "test.predictor.golden");
  for (int k = 0; k < 20; ++k) p.train_step(constant_velocity_batch(c, 32, rng));
  const uint64_t h = p.state_hash();
  if (std::getenv("PERNAV_PRINT_GOLDEN")) std::printf("GOLDEN predictor state hash: %s\n", common::to_hex(h).c_str());
  EXPECT_EQ(common::to_hex(h), "eea72b4cdaa38ffe");
}

TEST(Predictor, RejectsWrongInputSize) {
  learn::Predictor p(learn::PredictorConfig{});
  EXPECT_THROW(p.predict(MatF::Zero(36, 1)), std::invalid_argument);
}

}  // namespace
