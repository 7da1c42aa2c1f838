#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>

#include "raycast/mesh.h"
#include "raycast/raycast.h"

namespace raycast {
namespace {

// Pinned: frames differ across ISAs (shared/notes/dependencies.md), and a
// job's result must not depend on how many threads Embree would take.
constexpr const char* kDeviceConfig = "threads=1,isa=avx2";

std::string embree_error_name(RTCError e) {
  switch (e) {
    case RTC_ERROR_NONE: return "none";
    case RTC_ERROR_UNKNOWN: return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "error " + std::to_string(static_cast<int>(e));
}

void check_device(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw std::runtime_error(std::string("raycast: Embree failed in ") + what + ": " +
                             embree_error_name(e));
}

void check_spec(const CameraSpec& s) {
  auto fail = [](const std::string& field, const std::string& rule, double value) {
    throw std::invalid_argument("CameraSpec." + field + " must be " + rule + ", is " +
                                std::to_string(value));
  };
  if (s.width <= 0) fail("width", "> 0", s.width);
  if (s.height <= 0) fail("height", "> 0", s.height);
  if (!(s.hfov_deg > 0.0 && s.hfov_deg < 180.0)) fail("hfov_deg", "in (0, 180)", s.hfov_deg);
  if (!(s.max_range_m > 0.0) || !std::isfinite(s.max_range_m))
    fail("max_range_m", "> 0 and finite", s.max_range_m);
  if (!(s.mount_height_m > 0.0) || !std::isfinite(s.mount_height_m))
    fail("mount_height_m", "> 0", s.mount_height_m);
  if (s.packet_size != 1 && s.packet_size != 4 && s.packet_size != 8 && s.packet_size != 16)
    fail("packet_size", "1, 4, 8 or 16", s.packet_size);
}

// Attaches `mesh` to `scene` as one triangle geometry and returns it (owned
// by the scene) with its vertex buffer, which Embree pads for its 16-byte loads.
RTCGeometry attach_mesh(RTCDevice device, RTCScene scene, const TriangleMesh& mesh,
                        RTCBuildQuality quality, float** vertices_out, unsigned* id_out) {
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geom, quality);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.vertices.size()));
  auto* t = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), mesh.triangles.size()));
  check_device(device, "allocating a mesh");
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    v[3 * i + 0] = mesh.vertices[i].x;
    v[3 * i + 1] = mesh.vertices[i].y;
    v[3 * i + 2] = mesh.vertices[i].z;
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) t[3 * i + k] = mesh.triangles[i][k];
  rtcCommitGeometry(geom);
  *id_out = rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  if (vertices_out) *vertices_out = v;
  return geom;
}

template <int K>
struct Packet;
template <>
struct Packet<4> {
  using RayHit = RTCRayHit4;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect4(valid, s, c, r);
  }
};
template <>
struct Packet<8> {
  using RayHit = RTCRayHit8;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect8(valid, s, c, r);
  }
};
template <>
struct Packet<16> {
  using RayHit = RTCRayHit16;
  static void intersect(const int* valid, RTCScene s, RTCIntersectContext* c, RayHit* r) {
    rtcIntersect16(valid, s, c, r);
  }
};

// A NaN pose would make every ray miss and read as open floor: fail loudly.
void check_view(const char* what, const world2d::Pose2& robot, const HumanInView& human) {
  if (!std::isfinite(robot.x) || !std::isfinite(robot.y) || !std::isfinite(robot.yaw))
    throw std::invalid_argument(std::string("DepthCamera::") + what + ": robot pose is not finite");
  if (human.present && (!std::isfinite(human.x) || !std::isfinite(human.y)))
    throw std::invalid_argument(std::string("DepthCamera::") + what +
                                ": human position is not finite");
}

double wrap_angle(double a) {
  double w = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  if (w <= -std::numbers::pi) w += 2.0 * std::numbers::pi;
  return w;
}

}  // namespace

struct DepthCamera::Impl {
  CameraSpec spec;
  double tan_half_h = 0.0;
  double tan_half_v = 0.0;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCGeometry human_geometry = nullptr;  // owned by `scene`
  unsigned human_geometry_id = RTC_INVALID_GEOMETRY_ID;
  float* human_vertices = nullptr;       // Embree's buffer, rewritten when the human moves
  TriangleMesh human_mesh;               // at the origin

  // The human's placement as committed in `scene`.
  bool human_enabled = false;
  float human_x = 0.0f;
  float human_y = 0.0f;

  // Camera-frame ray directions (forward component 1, so a hit's t is its
  // depth along the optical axis), laid out packet by packet, lane by lane.
  int packet_count = 0;
  std::vector<float> right;      // along the camera's right axis
  std::vector<float> up;         // along the camera's up axis
  std::vector<int32_t> pixel;    // output index, or -1 for a lane outside the image
  std::vector<int32_t> valid;    // Embree lane mask: -1 active, 0 not
  // Where each ray meets the floor or the ceiling, clipped at the range. The
  // planes are horizontal and the camera's height fixed, so this does not
  // depend on the pose; starting Embree at this tfar spares it the two
  // largest triangles every ray would otherwise test (about 30 % faster).
  std::vector<float> plane_depth;
  std::vector<std::array<float, 4>> sample_rays;  // detect_human's scratch: direction, t_max

  Impl(const world2d::Scene& floor_plan, const CameraSpec& s) : spec(s) {
    check_spec(spec);
    tan_half_h = std::tan(spec.hfov_deg * std::numbers::pi / 360.0);
    tan_half_v = tan_half_h * spec.height / spec.width;
    build_rays();

    if (!(spec.mount_height_m < floor_plan.ceiling_height_m))
      throw std::invalid_argument(
          "CameraSpec.mount_height_m " + std::to_string(spec.mount_height_m) +
          " is not below the ceiling_height_m " + std::to_string(floor_plan.ceiling_height_m) +
          " of " + (floor_plan.source_path.empty() ? "scene '" + floor_plan.name + "'"
                                                   : floor_plan.source_path));
    ExtrusionSpec extrusion;
    extrusion.floor_and_ceiling = false;  // exact planes, in each ray's start tfar
    const TriangleMesh static_mesh = extrude_scene(floor_plan, extrusion);
    set_plane_depths(floor_plan.ceiling_height_m);
    human_mesh = human_prism();

    device = rtcNewDevice(kDeviceConfig);
    if (!device)
      throw std::runtime_error(std::string("raycast: rtcNewDevice(\"") + kDeviceConfig +
                               "\") failed: " + embree_error_name(rtcGetDeviceError(nullptr)));
    try {
      // One flat scene of two triangle geometries, DYNAMIC with LOW build
      // quality: Embree keeps a BVH per geometry and only refits the moved
      // human's (REFIT: a translated prism keeps its tree; about 8 us a move
      // against 16 us for a LOW rebuild). Measured with bench/raycast on all six scene
      // files, with the human moving every frame, this is 5 to 59 % faster
      // than a top scene of two instances: two-level traversal costs every
      // ray more than the re-commit costs the frame.
      scene = rtcNewScene(device);
      rtcSetSceneFlags(scene, RTC_SCENE_FLAG_DYNAMIC);
      rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_LOW);
      unsigned static_id = 0;
      attach_mesh(device, scene, static_mesh, RTC_BUILD_QUALITY_LOW, nullptr, &static_id);
      human_geometry = attach_mesh(device, scene, human_mesh, RTC_BUILD_QUALITY_REFIT,
                                   &human_vertices, &human_geometry_id);
      // Absent until placed: a disabled geometry, not one moved far away, so
      // an absent human cannot show up at any range.
      rtcDisableGeometry(human_geometry);
      rtcCommitScene(scene);
      check_device(device, "building the scene");
    } catch (...) {
      release();
      throw;
    }
  }

  ~Impl() { release(); }

  void release() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
    scene = nullptr;
    device = nullptr;
  }

  void build_rays() {
    const int k = spec.packet_size;
    const int tile_w = k == 1 ? 1 : (k == 4 ? 2 : 4);
    const int tile_h = k / tile_w;
    const int tiles_x = (spec.width + tile_w - 1) / tile_w;
    const int tiles_y = (spec.height + tile_h - 1) / tile_h;
    packet_count = tiles_x * tiles_y;
    const size_t lanes = static_cast<size_t>(packet_count) * k;
    right.assign(lanes, 0.0f);
    up.assign(lanes, 0.0f);
    pixel.assign(lanes, -1);
    valid.assign(lanes, 0);
    size_t lane = 0;
    for (int ty = 0; ty < tiles_y; ++ty)
      for (int tx = 0; tx < tiles_x; ++tx)
        for (int dy = 0; dy < tile_h; ++dy)
          for (int dx = 0; dx < tile_w; ++dx, ++lane) {
            const int col = tx * tile_w + dx;
            const int row = ty * tile_h + dy;
            if (col >= spec.width || row >= spec.height) continue;
            // Pixel centres; the image edges lie on the field of view.
            right[lane] = static_cast<float>((2.0 * (col + 0.5) / spec.width - 1.0) * tan_half_h);
            up[lane] = static_cast<float>((1.0 - 2.0 * (row + 0.5) / spec.height) * tan_half_v);
            pixel[lane] = row * spec.width + col;
            valid[lane] = -1;
          }
  }

  void set_plane_depths(double ceiling_height_m) {
    plane_depth.assign(up.size(), static_cast<float>(spec.max_range_m));
    for (size_t i = 0; i < up.size(); ++i) {
      const double u = up[i];  // the float slope the ray will carry
      double d = spec.max_range_m;
      if (u < 0.0) d = spec.mount_height_m / -u;
      if (u > 0.0) d = (ceiling_height_m - spec.mount_height_m) / u;
      plane_depth[i] = static_cast<float>(std::min(d, spec.max_range_m));
    }
  }

  void place_human(const HumanInView& human) {
    if (!human.present) {
      if (human_enabled) {
        rtcDisableGeometry(human_geometry);
        rtcCommitScene(scene);
        human_enabled = false;
      }
      return;
    }
    const float x = static_cast<float>(human.x);
    const float y = static_cast<float>(human.y);
    if (human_enabled && x == human_x && y == human_y) return;
    for (size_t i = 0; i < human_mesh.vertices.size(); ++i) {
      human_vertices[3 * i + 0] = human_mesh.vertices[i].x + x;
      human_vertices[3 * i + 1] = human_mesh.vertices[i].y + y;
      human_vertices[3 * i + 2] = human_mesh.vertices[i].z;
    }
    rtcUpdateGeometryBuffer(human_geometry, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry(human_geometry);
    if (!human_enabled) rtcEnableGeometry(human_geometry);
    rtcCommitScene(scene);
    human_enabled = true;
    human_x = x;
    human_y = y;
  }

  template <int K>
  void render_packets(const world2d::Pose2& robot, std::span<float> out) {
    using P = Packet<K>;
    const float c = static_cast<float>(std::cos(robot.yaw));
    const float s = static_cast<float>(std::sin(robot.yaw));
    const float ox = static_cast<float>(robot.x);
    const float oy = static_cast<float>(robot.y);
    const float oz = static_cast<float>(spec.mount_height_m);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) typename P::RayHit rh;
    for (int p = 0; p < packet_count; ++p) {
      const size_t base = static_cast<size_t>(p) * K;
      const float* r = &right[base];
      const float* u = &up[base];
      const float* t_far = &plane_depth[base];
      for (int i = 0; i < K; ++i) {
        // World direction = forward + r * right + u * up, with forward
        // (c, s, 0) and right (s, -c, 0).
        rh.ray.org_x[i] = ox;
        rh.ray.org_y[i] = oy;
        rh.ray.org_z[i] = oz;
        rh.ray.dir_x[i] = c + r[i] * s;
        rh.ray.dir_y[i] = s - r[i] * c;
        rh.ray.dir_z[i] = u[i];
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = t_far[i];
        rh.ray.time[i] = 0.0f;
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.ray.id[i] = 0;
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      P::intersect(&valid[base], scene, &context, &rh);
      // A miss leaves tfar at floor, ceiling or range: no per-pixel branch needed.
      const int32_t* pix = &pixel[base];
      for (int i = 0; i < K; ++i)
        if (pix[i] >= 0) out[pix[i]] = rh.ray.tfar[i];
    }
  }

  void render_single(const world2d::Pose2& robot, std::span<float> out) {
    const float c = static_cast<float>(std::cos(robot.yaw));
    const float s = static_cast<float>(std::sin(robot.yaw));
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCRayHit rh;
    for (size_t i = 0; i < pixel.size(); ++i) {
      rh.ray.org_x = static_cast<float>(robot.x);
      rh.ray.org_y = static_cast<float>(robot.y);
      rh.ray.org_z = static_cast<float>(spec.mount_height_m);
      rh.ray.dir_x = c + right[i] * s;
      rh.ray.dir_y = s - right[i] * c;
      rh.ray.dir_z = up[i];
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = plane_depth[i];
      rh.ray.time = 0.0f;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.id = 0;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene, &context, &rh);
      out[pixel[i]] = rh.ray.tfar;
    }
  }

  // Casts the sample rays (origin the camera, t = 1 at each aim point) and
  // tells whether any meets the human first with t <= its t_max.
  bool any_reaches_human(const float org[3], const std::vector<std::array<float, 4>>& rays) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    alignas(64) RTCRayHit16 rh;
    alignas(64) int lane_valid[16];
    for (size_t first = 0; first < rays.size(); first += 16) {
      for (int i = 0; i < 16; ++i) {
        const size_t k = first + i;
        lane_valid[i] = k < rays.size() ? -1 : 0;
        const std::array<float, 4>& ray = rays[k < rays.size() ? k : first];
        rh.ray.org_x[i] = org[0];
        rh.ray.org_y[i] = org[1];
        rh.ray.org_z[i] = org[2];
        rh.ray.dir_x[i] = ray[0];
        rh.ray.dir_y[i] = ray[1];
        rh.ray.dir_z[i] = ray[2];
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = ray[3];
        rh.ray.time[i] = 0.0f;
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.ray.id[i] = 0;
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(lane_valid, scene, &context, &rh);
      for (int i = 0; i < 16; ++i)
        if (lane_valid[i] && rh.hit.geomID[i] == human_geometry_id)
          return true;
    }
    return false;
  }

  HumanDetection detect(const world2d::Pose2& robot, const HumanInView& human) {
    place_human(human);
    if (!human.present) return {};
    const double to_x = human.x - robot.x;
    const double to_y = human.y - robot.y;
    const double d_centre = std::hypot(to_x, to_y);
    // Aim inside the prism's inscribed circle, a little in from its edge, so
    // that an unobstructed sample ray cannot graze past a flat side.
    const double r_aim = 0.98 * kHumanRadius_m * std::cos(std::numbers::pi / kHumanSides);
    if (d_centre <= r_aim) return {};  // camera inside the human: no view of it
    const double centre_bearing = std::atan2(to_y, to_x);
    const double centre_rel = wrap_angle(centre_bearing - robot.yaw);
    const double half_width = std::asin(r_aim / d_centre);
    // The silhouette's bearings that lie inside the horizontal FOV: a human
    // at the image edge shows only a sliver, and the samples go there.
    const double half_fov = std::atan(tan_half_h);
    const double rel_lo = std::max(centre_rel - half_width, -half_fov);
    const double rel_hi = std::min(centre_rel + half_width, half_fov);
    if (!(rel_lo < rel_hi)) return {};
    const double rel_mid = 0.5 * (rel_lo + rel_hi);
    const double rel_half = 0.5 * (rel_hi - rel_lo);

    const float org[3] = {static_cast<float>(robot.x), static_cast<float>(robot.y),
                          static_cast<float>(spec.mount_height_m)};
    const double z0 = spec.mount_height_m;
    std::vector<std::array<float, 4>>& rays = sample_rays;
    rays.clear();
    // Five bearings across the visible width, five heights within the band
    // the image covers at that depth (a couch can hide all but the head).
    for (const double f : {0.0, -0.45, 0.45, -0.9, 0.9}) {
      const double bearing = robot.yaw + rel_mid + f * rel_half;
      const double bx = std::cos(bearing), by = std::sin(bearing);
      // Where this bearing meets the aiming circle on the near side.
      const double along = bx * to_x + by * to_y;
      const double perp2 = d_centre * d_centre - along * along;
      const double reach = along - std::sqrt(std::max(0.0, r_aim * r_aim - perp2));
      const double depth = reach * std::cos(bearing - robot.yaw);  // along the optical axis
      if (!(depth > 0.0) || depth > spec.max_range_m) continue;
      const double band = 0.98 * tan_half_v * depth;
      const double lo = std::max(0.02 * kHumanHeight_m, z0 - band);
      const double hi = std::min(0.98 * kHumanHeight_m, z0 + band);
      if (lo > hi) continue;
      for (const double g : {0.5, 0.05, 0.95, 0.28, 0.72}) {
        const double z = lo + g * (hi - lo);
        // t = 1 at the aim point and t scales with depth, so t_max bounds
        // the hit's depth by the range.
        rays.push_back({static_cast<float>(bx * reach), static_cast<float>(by * reach),
                        static_cast<float>(z - z0), static_cast<float>(spec.max_range_m / depth)});
      }
    }
    if (!any_reaches_human(org, rays)) return {};
    HumanDetection out;
    out.k_H = 1;
    out.d_H_m = d_centre;
    out.delta_alpha_H_rad = centre_rel;
    return out;
  }
};

DepthCamera::DepthCamera(const world2d::Scene& scene, const CameraSpec& spec)
    : impl_(std::make_unique<Impl>(scene, spec)) {}
DepthCamera::~DepthCamera() = default;
DepthCamera::DepthCamera(DepthCamera&&) noexcept = default;
DepthCamera& DepthCamera::operator=(DepthCamera&&) noexcept = default;

const CameraSpec& DepthCamera::spec() const { return impl_->spec; }
int DepthCamera::pixel_count() const { return impl_->spec.width * impl_->spec.height; }

void DepthCamera::render(const world2d::Pose2& robot, const HumanInView& human,
                         std::span<float> out_m) {
  if (out_m.size() != static_cast<size_t>(pixel_count()))
    throw std::invalid_argument("DepthCamera::render: output has " +
                                std::to_string(out_m.size()) + " floats, the frame " +
                                std::to_string(pixel_count()));
  check_view("render", robot, human);
  impl_->place_human(human);
  switch (impl_->spec.packet_size) {
    case 16: impl_->render_packets<16>(robot, out_m); break;
    case 8: impl_->render_packets<8>(robot, out_m); break;
    case 4: impl_->render_packets<4>(robot, out_m); break;
    default: impl_->render_single(robot, out_m); break;
  }
}

std::vector<float> DepthCamera::render(const world2d::Pose2& robot, const HumanInView& human) {
  std::vector<float> frame(static_cast<size_t>(pixel_count()));
  render(robot, human, frame);
  return frame;
}

HumanDetection DepthCamera::detect_human(const world2d::Pose2& robot, const HumanInView& human) {
  check_view("detect_human", robot, human);
  return impl_->detect(robot, human);
}

}  // namespace raycast
