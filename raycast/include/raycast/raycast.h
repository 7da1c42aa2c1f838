// The robot's depth camera (an Intel RealSense D455 stand-in, paper section
// IV-A): Embree ray packets against the extruded scene plus the human, depth
// along the optical axis, pixel-dropout noise, and the ray-checked human
// detection (k_H, d_H, delta-alpha_H) of the state space (paper section III-C).
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "common/rng.h"
#include "world2d/scene.h"

namespace raycast {

struct CameraSpec {
  int width = 128;
  int height = 80;
  double hfov_deg = 87.0;  // 120 for VAE-FOV-120; vertical FOV follows from the aspect ratio
  double mount_height_m = 0.45;  // optical centre above the robot centre
  double max_range_m = 6.0;      // z-depth clip: no hit or farther reads this
  // The ceiling is the scene's (world2d::Scene::ceiling_height_m).
  // Rays per Embree call: 1, 4 (2x2 tiles), 8 (4x2) or 16 (4x4). Frames are
  // bit-identical for every value (tested); only the speed differs.
  int packet_size = 16;
};

// Where the human stands this step. Absent (ablations, human mode 4) removes
// it from the rendered world and from detection.
struct HumanInView {
  bool present = false;
  double x = 0.0;
  double y = 0.0;
};

// The state-space triple of the paper. Not seen: k_H = 0, d_H = -1 m,
// delta-alpha_H = 0 rad.
struct HumanDetection {
  int k_H = 0;
  double d_H_m = -1.0;              // robot centre to human centre
  double delta_alpha_H_rad = 0.0;   // bearing of the human centre from the heading, (-pi, pi]
};

// Holds one Embree device (threads=1, isa=avx2: frames differ across ISAs)
// and one scene of two triangle geometries, the extruded static scene and the
// human's prism. The human moves by rewriting its vertices (Embree refits
// only its BVH) and is removed by disabling its geometry; this flat layout
// renders faster than an instanced one (raycast/README.md). Not thread-safe
// (render and detect_human re-commit when the human moved): one camera per
// thread or process.
class DepthCamera {
 public:
  // Throws std::invalid_argument for a bad spec (naming the field) or scene
  // (see extrude_scene; also a camera not below the scene's ceiling),
  // std::runtime_error when Embree fails.
  explicit DepthCamera(const world2d::Scene& scene, const CameraSpec& spec = {});
  ~DepthCamera();
  DepthCamera(const DepthCamera&) = delete;
  DepthCamera& operator=(const DepthCamera&) = delete;
  DepthCamera(DepthCamera&&) noexcept;
  DepthCamera& operator=(DepthCamera&&) noexcept;

  const CameraSpec& spec() const;
  int pixel_count() const;  // width * height

  // One clean frame, metres, row-major, row 0 at the top, column 0 at the
  // left. The camera looks along the robot's yaw from (x, y, mount height).
  // out_m.size() must equal pixel_count().
  void render(const world2d::Pose2& robot, const HumanInView& human, std::span<float> out_m);
  std::vector<float> render(const world2d::Pose2& robot, const HumanInView& human);

  // k_H = 1 when a sample ray from the camera towards the human's visible
  // silhouette, inside the camera's frustum, meets the human first within
  // max_range_m of depth.
  HumanDetection detect_human(const world2d::Pose2& robot, const HumanInView& human);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Training-time sensor noise: each pixel independently becomes 0 (an invalid
// RealSense reading) with probability `rate`, drawn from `rng` in pixel order.
// Throws std::invalid_argument unless 0 <= rate <= 1.
void apply_dropout(std::span<float> frame_m, double rate, common::Rng& rng);
// The same on a copy, leaving the clean frame as it is.
std::vector<float> with_dropout(std::span<const float> clean_m, double rate, common::Rng& rng);

}  // namespace raycast
