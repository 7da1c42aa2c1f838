// Depth-camera speed (docs/design.md section 8): frames/s of DepthCamera::render
// for each packet size, of a bare Embree packet loop over the same scene and
// rays, their ratio, and the cost of detect_human. Prints figures; never a test.
//
//   raycast_bench [--frames N] [--repeats R]
#include <embree3/rtcore.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/rng.h"
#include "raycast/mesh.h"
#include "raycast/raycast.h"
#include "world2d/testing/scenes.h"
#include "world2d/world2d.h"

namespace {

using Clock = std::chrono::steady_clock;

double thread_cpu_s() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <class F>
double median_rate(int repeats, int count, F&& run) {
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    run();
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    rates.push_back(count / s);
  }
  return median(rates);
}

struct View {
  world2d::Pose2 robot;
  raycast::HumanInView human;
};

// Robot and human in free space inside the scene's rooms, looking anywhere.
std::vector<View> sample_views(const world2d::Scene& scene, int n, uint64_t seed) {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  for (const world2d::Room& room : scene.rooms)
    for (const world2d::Vec2& v : room.area) {
      x0 = std::min(x0, v.x), y0 = std::min(y0, v.y);
      x1 = std::max(x1, v.x), y1 = std::max(y1, v.y);
    }
  common::Rng rng(seed, "raycast-bench-views");
  auto free_point = [&](double clearance_m) {
    for (;;) {
      const world2d::Vec2 p{rng.uniform(x0, x1), rng.uniform(y0, y1)};
      if (world2d::room_containing(scene, p) && world2d::distance_to_obstacles(scene, p) > clearance_m)
        return p;
    }
  };
  std::vector<View> views;
  while (static_cast<int>(views.size()) < n) {
    const world2d::Vec2 r = free_point(0.2), h = free_point(0.27);
    View v;
    v.robot = {r.x, r.y, rng.uniform(-std::numbers::pi, std::numbers::pi)};
    v.human = {true, h.x, h.y};
    if (std::hypot(r.x - h.x, r.y - h.y) > 0.6) views.push_back(v);
  }
  return views;
}

// The bare loop: the camera's Embree scene built the same way (one DYNAMIC
// scene of two triangle geometries, build quality LOW, REFIT for the human;
// floor and ceiling as exact planes in each ray's start tfar) and the same
// rays, rtcIntersect16 into a buffer, nothing else per pixel. `instanced` builds a top scene of
// two instances instead, `planes = false` puts floor and ceiling into the
// mesh as triangles: the layouts not chosen, to show what they would cost.
class BareLoop {
 public:
  BareLoop(const world2d::Scene& scene, const raycast::CameraSpec& spec, const raycast::HumanInView& human,
           bool instanced, bool planes)
      : planes_(planes), spec_(spec) {
    device_ = rtcNewDevice("threads=1,isa=avx2");
    if (!device_) throw std::runtime_error("rtcNewDevice failed");
    tan_h_ = std::tan(spec.hfov_deg * std::numbers::pi / 360.0);
    tan_v_ = tan_h_ * spec.height / spec.width;
    raycast::ExtrusionSpec ex;
    ex.floor_and_ceiling = !planes;
    ex.floor_margin_m = spec.max_range_m * std::sqrt(1.0 + tan_h_ * tan_h_) + 1.0;
    const raycast::TriangleMesh room = raycast::extrude_scene(scene, ex);
    raycast::TriangleMesh person = raycast::human_prism();
    top_ = rtcNewScene(device_);
    rtcSetSceneFlags(top_, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(top_, RTC_BUILD_QUALITY_LOW);
    person_ = person;
    if (instanced) {
      children_.push_back(mesh_scene(room));
      children_.push_back(mesh_scene(person));
      attach_instance(children_[0], 0.0f, 0.0f);
      human_ = attach_instance(children_[1], static_cast<float>(human.x), static_cast<float>(human.y));
    } else {
      attach_mesh(top_, room, RTC_BUILD_QUALITY_LOW);
      human_ = attach_mesh(top_, person, RTC_BUILD_QUALITY_REFIT, &human_vertices_);
    }
    instanced_ = instanced;
    move_human(static_cast<float>(human.x), static_cast<float>(human.y));
  }

  // What each layout must do when the human moves: a new transform, or new
  // vertices; then the commit.
  void move_human(float x, float y) {
    if (instanced_) {
      const float xfm[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, x, y, 0};
      rtcSetGeometryTransform(human_, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    } else {
      for (size_t i = 0; i < person_.vertices.size(); ++i) {
        human_vertices_[3 * i] = person_.vertices[i].x + x;
        human_vertices_[3 * i + 1] = person_.vertices[i].y + y;
        human_vertices_[3 * i + 2] = person_.vertices[i].z;
      }
      rtcUpdateGeometryBuffer(human_, RTC_BUFFER_TYPE_VERTEX, 0);
    }
    rtcCommitGeometry(human_);
    rtcCommitScene(top_);
  }
  ~BareLoop() {
    rtcReleaseScene(top_);
    for (RTCScene c : children_) rtcReleaseScene(c);
    rtcReleaseDevice(device_);
  }

  // World rays of one pose in 4x4-tile packet order: per packet 16 dx, 16 dy,
  // 16 dz and 16 floor-or-ceiling depths.
  std::vector<float> rays_for(const world2d::Pose2& pose, double ceiling_height_m) const {
    const int tiles_x = spec_.width / 4, tiles_y = spec_.height / 4;
    std::vector<float> rays;
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    for (int ty = 0; ty < tiles_y; ++ty)
      for (int tx = 0; tx < tiles_x; ++tx)
        for (int dy = 0; dy < 4; ++dy)
          for (int dx = 0; dx < 4; ++dx) {
            const int col = tx * 4 + dx, row = ty * 4 + dy;
            const float r = static_cast<float>((2.0 * (col + 0.5) / spec_.width - 1.0) * tan_h_);
            const float u = static_cast<float>((1.0 - 2.0 * (row + 0.5) / spec_.height) * tan_v_);
            const float cf = static_cast<float>(c), sf = static_cast<float>(s);
            const size_t packet = static_cast<size_t>(ty * tiles_x + tx), lane = dy * 4 + dx;
            rays.resize(std::max(rays.size(), (packet + 1) * 64));
            rays[packet * 64 + lane] = cf + r * sf;
            rays[packet * 64 + 16 + lane] = sf - r * cf;
            rays[packet * 64 + 32 + lane] = u;
            double d = spec_.max_range_m;
            if (u < 0) d = spec_.mount_height_m / -u;
            if (u > 0) d = (ceiling_height_m - spec_.mount_height_m) / u;
            rays[packet * 64 + 48 + lane] = static_cast<float>(std::min(d, spec_.max_range_m));
          }
    return rays;
  }

  void frame(const world2d::Pose2& pose, const std::vector<float>& rays, float* out) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 rh;
    alignas(64) const int valid[16] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};
    const float ox = static_cast<float>(pose.x), oy = static_cast<float>(pose.y);
    const float oz = static_cast<float>(spec_.mount_height_m);
    const float range = static_cast<float>(spec_.max_range_m);
    const size_t packets = rays.size() / 64;
    for (size_t p = 0; p < packets; ++p) {
      const float* d = &rays[p * 64];
      for (int i = 0; i < 16; ++i) {
        rh.ray.org_x[i] = ox;
        rh.ray.org_y[i] = oy;
        rh.ray.org_z[i] = oz;
        rh.ray.dir_x[i] = d[i];
        rh.ray.dir_y[i] = d[16 + i];
        rh.ray.dir_z[i] = d[32 + i];
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = planes_ ? d[48 + i] : range;
        rh.ray.time[i] = 0.0f;
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.ray.id[i] = 0;
        rh.ray.flags[i] = 0;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, top_, &context, &rh);
      std::memcpy(out + p * 16, rh.ray.tfar, sizeof rh.ray.tfar);
    }
  }

 private:
  RTCGeometry attach_mesh(RTCScene scene, const raycast::TriangleMesh& mesh, RTCBuildQuality quality,
                          float** vertices_out = nullptr) {
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(g, quality);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          12, mesh.vertices.size()));
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             12, mesh.triangles.size()));
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      v[3 * i] = mesh.vertices[i].x;
      v[3 * i + 1] = mesh.vertices[i].y;
      v[3 * i + 2] = mesh.vertices[i].z;
    }
    for (size_t i = 0; i < mesh.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) t[3 * i + k] = mesh.triangles[i][k];
    rtcCommitGeometry(g);
    rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    if (vertices_out) *vertices_out = v;
    return g;
  }
  RTCScene mesh_scene(const raycast::TriangleMesh& mesh) {
    RTCScene scene = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    attach_mesh(scene, mesh, RTC_BUILD_QUALITY_HIGH);
    rtcCommitScene(scene);
    return scene;
  }
  RTCGeometry attach_instance(RTCScene child, float x, float y) {
    RTCGeometry inst = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, child);
    const float xfm[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, x, y, 0};
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcCommitGeometry(inst);
    rtcAttachGeometry(top_, inst);
    rtcReleaseGeometry(inst);
    return inst;
  }

  RTCDevice device_ = nullptr;
  RTCScene top_ = nullptr;
  std::vector<RTCScene> children_;
  bool instanced_ = false;
  bool planes_ = true;
  RTCGeometry human_ = nullptr;  // owned by top_
  float* human_vertices_ = nullptr;
  raycast::TriangleMesh person_;
  raycast::CameraSpec spec_;
  double tan_h_ = 0.0, tan_v_ = 0.0;
};

// Every contender runs once per round, rounds interleaved, so that load from
// other processes falls on all of them alike; ratios are taken within a round.
struct Contender {
  std::string name;
  int frames;
  std::function<void(int)> run;  // renders `frames` frames
  std::vector<double> fps = {};      // wall clock
  std::vector<double> cpu_fps = {};  // this thread's CPU time: less disturbed by other processes
};

void run_and_print(std::vector<Contender>& contenders, int repeats) {
  for (Contender& c : contenders) c.run(std::max(1, c.frames / 10));  // warm caches
  for (int r = 0; r < repeats; ++r)
    for (Contender& c : contenders) {
      const double cpu0 = thread_cpu_s();
      const auto t0 = Clock::now();
      c.run(c.frames);
      c.fps.push_back(c.frames / std::chrono::duration<double>(Clock::now() - t0).count());
      c.cpu_fps.push_back(c.frames / (thread_cpu_s() - cpu0));
    }
  std::printf("  %-50s %9s %7s %9s %7s\n", "", "wall f/s", "x bare", "cpu f/s", "x bare");
  for (const Contender& c : contenders) {
    std::vector<double> ratio, cpu_ratio;
    for (int r = 0; r < repeats; ++r) {
      ratio.push_back(c.fps[r] / contenders[0].fps[r]);
      cpu_ratio.push_back(c.cpu_fps[r] / contenders[0].cpu_fps[r]);
    }
    std::printf("  %-50s %9.0f %7.3f %9.0f %7.3f\n", c.name.c_str(), median(c.fps), median(ratio),
                median(c.cpu_fps), median(cpu_ratio));
  }
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 4000, repeats = 5;
  std::string scenes_dir = PERNAV_SOURCE_DIR "/experiments/scenes";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--scenes")) scenes_dir = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: %s [--frames N] [--repeats R] [--scenes DIR]\n", argv[0]);
      return 2;
    }
  }
  std::printf("Embree isa=avx2 threads=1, 128 x 80, 87 deg unless said; %d frames per run, median of %d runs\n",
              frames, repeats);
  constexpr int kViews = 8;
  std::vector<float> out(128 * 80);
  std::vector<world2d::Scene> scenes;
  for (const std::string& name : world2d::list_scene_names(scenes_dir))
    scenes.push_back(world2d::load_scene_by_name(scenes_dir, name));
  // The living room first, with every contender; then the other scenes.
  std::stable_partition(scenes.begin(), scenes.end(),
                        [](const world2d::Scene& s) { return s.name == "living_room"; });
  if (scenes.empty() || scenes.front().name != "living_room")
    scenes.insert(scenes.begin(), raycast_test::living_room());

  for (size_t si = 0; si < scenes.size(); ++si) {
    const world2d::Scene& room = scenes[si];
    const bool full = si == 0;
    std::printf("scene %s (%s): %zu triangles with floor and ceiling + human prism %zu\n", room.name.c_str(),
                room.source_path.c_str(), raycast::extrude_scene(room).triangles.size(),
                raycast::human_prism().triangles.size());
    const std::vector<View> views = sample_views(room, kViews, 1);
    const raycast::HumanInView still = views[0].human;  // fixed for the like-for-like comparison
    std::vector<Contender> contenders;
    BareLoop bare(room, {}, still, false, true), bare_instanced(room, {}, still, true, true);
    BareLoop bare_triangles(room, {}, still, false, false);
    std::vector<std::vector<float>> rays;
    for (const View& v : views) rays.push_back(bare.rays_for(v.robot, room.ceiling_height_m));
    contenders.push_back({"bare rtcIntersect16 loop, 4x4 tiles", frames, [&](int n) {
      for (int f = 0; f < n; ++f) bare.frame(views[f % kViews].robot, rays[f % kViews], out.data());
    }});
    if (full) {
      contenders.push_back({"bare loop, two-instance layout (not used)", frames, [&](int n) {
        for (int f = 0; f < n; ++f) bare_instanced.frame(views[f % kViews].robot, rays[f % kViews], out.data());
      }});
      contenders.push_back({"bare loop, floor+ceiling as triangles (not used)", frames, [&](int n) {
        for (int f = 0; f < n; ++f) bare_triangles.frame(views[f % kViews].robot, rays[f % kViews], out.data());
      }});
    }
    // The layout decision: both with the human moving every frame, as in an episode.
    auto moving = [&](BareLoop& loop) {
      return [&](int n) {
        for (int f = 0; f < n; ++f) {
          const raycast::HumanInView& h = views[f % kViews].human;
          loop.move_human(static_cast<float>(h.x + 1e-4 * (f % 97)), static_cast<float>(h.y));
          loop.frame(views[f % kViews].robot, rays[f % kViews], out.data());
        }
      };
    };
    contenders.push_back({"bare loop, human moving every frame", frames, moving(bare)});
    contenders.push_back({"bare loop, two instances, human moving (not used)", frames, moving(bare_instanced)});
    std::vector<std::unique_ptr<raycast::DepthCamera>> cams;
    for (int packet : full ? std::vector<int>{16, 8, 4, 1} : std::vector<int>{16}) {
      raycast::CameraSpec spec;
      spec.packet_size = packet;
      cams.push_back(std::make_unique<raycast::DepthCamera>(room, spec));
      raycast::DepthCamera* cam = cams.back().get();
      contenders.push_back({"render, packet " + std::to_string(packet) + ", human still",
                            packet == 1 ? frames / 4 : frames, [&, cam](int n) {
        for (int f = 0; f < n; ++f) cam->render(views[f % kViews].robot, still, out);
      }});
    }
    raycast::DepthCamera* cam16 = cams.front().get();
    contenders.push_back({"render, packet 16, human moving every frame", frames, [&](int n) {
      for (int f = 0; f < n; ++f) {
        raycast::HumanInView h = views[f % kViews].human;
        h.x += 1e-4 * (f % 97);
        cam16->render(views[f % kViews].robot, h, out);
      }
    }});
    raycast::CameraSpec wide;
    wide.hfov_deg = 120.0;
    if (full) {
      cams.push_back(std::make_unique<raycast::DepthCamera>(room, wide));
      raycast::DepthCamera* wide_cam = cams.back().get();
      contenders.push_back({"render, packet 16, 120 deg FOV, human still", frames, [&, wide_cam](int n) {
        for (int f = 0; f < n; ++f) wide_cam->render(views[f % kViews].robot, still, out);
      }});
    }
    run_and_print(contenders, repeats);
  }

  const world2d::Scene& room = scenes.front();
  // detect_human over many views; each call also places the human.
  raycast::DepthCamera cam(room);
  const std::vector<View> many = sample_views(room, 512, 2);
  int seen = 0;
  for (const View& v : many) seen += cam.detect_human(v.robot, v.human).k_H;
  // CPU time of this thread, median over repeats: wall time is meaningless
  // while other processes share the cores.
  std::vector<double> moving_us, placed_us;
  for (int r = 0; r < repeats; ++r) {
    double c0 = thread_cpu_s();
    for (int k = 0; k < 20; ++k)
      for (const View& v : many) cam.detect_human(v.robot, v.human);  // a new place every call
    moving_us.push_back(1e6 * (thread_cpu_s() - c0) / (20.0 * many.size()));
    double placed_s = 0.0;
    for (const View& v : many) {
      cam.render(v.robot, v.human, out);  // places the human, as an environment step does
      c0 = thread_cpu_s();
      for (int k = 0; k < 20; ++k) cam.detect_human(v.robot, v.human);
      placed_s += thread_cpu_s() - c0;
    }
    placed_us.push_back(1e6 * placed_s / (20.0 * many.size()));
  }
  std::printf("detect_human, human already placed by render: %.2f us per call (cpu); seen in %d of %zu views\n",
              median(placed_us), seen, many.size());
  std::printf("detect_human, human moved by the call itself: %.2f us per call (cpu)\n", median(moving_us));
  return 0;
}
