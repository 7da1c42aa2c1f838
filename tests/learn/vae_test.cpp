// The beta-VAE must learn: it reconstructs synthetic depth frames it has not
// seen and removes dropout noise; it resumes exactly; its hash is golden.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/hash.h"
#include "learn/checkpoint.h"
#include "learn/vae.h"
#include "synthetic_depth.h"

namespace {

using learn::MatF;

double per_pixel_mse(const MatF& a, const MatF& b) { return double((a - b).squaredNorm()) / double(a.size()); }

TEST(BetaVae, ShapesAndLayout) {
  learn::BetaVae vae(learn::VaeConfig{});
  EXPECT_EQ(vae.frame_size(), 128 * 80);
  common::Rng rng(1, "test.vae.shapes");
  const MatF frames = learn_test::random_frames(3, rng);
  const MatF z = vae.encode(frames);
  EXPECT_EQ(z.rows(), 32);
  EXPECT_EQ(z.cols(), 3);
  const MatF x = vae.decode(z);
  EXPECT_EQ(x.rows(), 128 * 80);
  EXPECT_GE(x.minCoeff(), 0.0f);
  EXPECT_LE(x.maxCoeff(), 1.0f);
  // Batch 1 and batch 3 encode the same frame to the same latent (within
  // rounding: Eigen may pick a different kernel for one column).
  const MatF z1 = vae.encode(frames.col(1));
  EXPECT_LT((z1 - z.col(1)).cwiseAbs().maxCoeff(), 1e-5f);
  EXPECT_THROW(vae.encode(MatF::Zero(100, 1)), std::invalid_argument);
}

TEST(BetaVae, ReconstructsAndDenoisesSyntheticDepth) {
  learn::VaeConfig c;
  c.seed = 3;
  c.lr = 2e-3;
  learn::BetaVae vae(c);
  common::Rng rng(3, "test.vae.data");
  const MatF train = learn_test::random_frames(256, rng);
  const MatF test = learn_test::random_frames(64, rng);
  common::Rng noise(3, "test.vae.dropout");
  // 8,000 frames seen (about 20 s on one core): the shortest run that clears
  // the bars below with a margin.
  const int batch = 16, steps = 500;
  learn::VaeTrainStats st;
  for (int k = 0; k < steps; ++k) {
    const MatF clean = train.middleCols((k * batch) % train.cols(), batch);
    st = vae.train_step(learn::add_dropout(clean, 0.05, noise), clean);
    if (std::getenv("VAE_VERBOSE") && k % 50 == 0)
      std::printf("step %d loss %.2f rec %.2f kl %.2f\n", k, st.loss, st.reconstruction, st.kl);
  }
  const MatF mean_frame = train.rowwise().mean();
  const double baseline = per_pixel_mse(test, mean_frame.replicate(1, test.cols()));
  const double clean_mse = per_pixel_mse(vae.reconstruct(test), test);
  const MatF dropped = learn::add_dropout(test, 0.05, noise);
  const double dropout_mse = per_pixel_mse(dropped, test);
  const double denoised_mse = per_pixel_mse(vae.reconstruct(dropped), test);
  std::printf("VAE held-out per-pixel MSE: mean-frame baseline %.5f, reconstruction %.5f; dropout frame %.5f, "
              "its reconstruction %.5f (final train loss %.1f, KL %.1f)\n",
              baseline, clean_mse, dropout_mse, denoised_mse, st.loss, st.kl);
  EXPECT_LT(clean_mse, 0.5 * baseline);
  EXPECT_LT(clean_mse, 0.015);
  EXPECT_LT(denoised_mse, dropout_mse);
}

TEST(BetaVae, ResumeFromCheckpointIsBitIdentical) {
  learn::VaeConfig c;
  c.seed = 5;
  common::Rng rng(5, "test.vae.resume");
  const MatF frames = learn_test::random_frames(8, rng);
  common::Rng noise_a(5, "test.vae.resume.noise"), noise_b(5, "test.vae.resume.noise");
  auto step = [&](learn::BetaVae& vae, common::Rng& noise, int k) {
    const MatF clean = frames.middleCols((k * 4) % 8, 4);
    vae.train_step(learn::add_dropout(clean, 0.05, noise), clean);
  };
  learn::BetaVae full(c);
  for (int k = 0; k < 4; ++k) step(full, noise_a, k);
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("pernav_learn_vae_" + std::to_string(::getpid()) + ".ckpt");
  {
    learn::BetaVae first(c);
    for (int k = 0; k < 2; ++k) step(first, noise_b, k);
    first.save(path);
  }
  learn::VaeConfig other = c;
  other.seed = 99;  // different initial weights and noise stream: all must come from the file
  learn::BetaVae resumed(other);
  resumed.load(path);
  for (int k = 2; k < 4; ++k) step(resumed, noise_b, k);
  EXPECT_EQ(resumed.weight_hash(), full.weight_hash());
  EXPECT_EQ(resumed.state_hash(), full.state_hash());
  EXPECT_EQ(resumed.encode(frames), full.encode(frames));

  learn::VaeConfig wider = c;
  wider.channels[5] = 64;
  learn::BetaVae mismatched(wider);
  try {
    mismatched.load(path);
    ADD_FAILURE() << "loading into a different architecture must fail";
  } catch (const learn::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("config.shape"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(BetaVae, GoldenWeightHash) {
  // Two steps of the paper-sized VAE. PERNAV_PRINT_GOLDEN=1 prints the value.
  learn::VaeConfig c;
  c.seed = 2023;
  learn::BetaVae vae(c);
  common::Rng rng(2023, "test.vae.golden");
  const MatF frames = learn_test::random_frames(4, rng);
  for (int k = 0; k < 2; ++k) vae.train_step(learn::add_dropout(frames, 0.05, rng), frames);
  const uint64_t h = vae.state_hash();
  if (std::getenv("PERNAV_PRINT_GOLDEN")) std::printf("GOLDEN vae state hash: %s\n", common::to_hex(h).c_str());
  EXPECT_EQ(common::to_hex(h), "7e7fbb435f8f49f6");  // FixedOrder, either ISA
}

TEST(BetaVae, LinearDepthInput) {
  const std::vector<float> d{0.0f, 3.0f, 6.0f, 9.0f, std::numeric_limits<float>::quiet_NaN(), -1.0f};
  std::vector<float> out(d.size());
  learn::depth_input(learn::VaeConfig{}, d, out);
  EXPECT_EQ(out, (std::vector<float>{0.0f, 0.5f, 1.0f, 1.0f, 1.0f, 0.0f}));
  EXPECT_FLOAT_EQ(learn::depth_of_input(learn::VaeConfig{}, 0.5f), 3.0f);
}

TEST(BetaVae, InverseDepthInputIsFinerNearTheCamera) {
  learn::VaeConfig c;
  c.inverse_depth = true;  // near_m 0.1, range_m 6
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> d{0.0f, 0.05f, 0.1f, 0.5f, 0.6f, 6.0f, 9.0f, nan, -1.0f};
  std::vector<float> out(d.size());
  learn::depth_input(c, d, out);
  // Dropped (0), nearer than near_m and negative read as near; past the range and no return as far.
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_EQ(out[1], 0.0f);
  EXPECT_NEAR(out[2], 0.0f, 1e-6);
  EXPECT_NEAR(out[5], 1.0f, 1e-6);
  EXPECT_EQ(out[6], 1.0f);
  EXPECT_EQ(out[7], 1.0f);
  EXPECT_EQ(out[8], 0.0f);
  // (1/0.1 - 1/0.5) / (1/0.1 - 1/6) = 8 / 9.8333
  EXPECT_NEAR(out[3], 8.0 / (10.0 - 1.0 / 6.0), 1e-6);
  // From 0.5 to 0.6 m the input moves twice as far as d / 6 m moves it.
  EXPECT_NEAR((out[4] - out[3]) / (0.1 / 6.0), 2.03, 0.01);
  for (float x : {0.0f, 0.3f, 0.8136f, 1.0f}) {
    std::vector<float> back(1);
    learn::depth_input(c, std::vector<float>{learn::depth_of_input(c, x)}, back);
    EXPECT_NEAR(back[0], x, 1e-5) << x;
  }
}

}  // namespace
