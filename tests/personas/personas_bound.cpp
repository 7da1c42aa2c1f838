// Authoring aid (experiments/personas/README.md): an optimistic bound on what timing allows.
// Run from the source tree: build/tests/personas/personas_bound [--no-ramp] SCENE FILE.toml...
// Optimistic bound: start -> W1 -> W2 -> goal polylines, the robot leaving after delay D at
// 0.5 m/s^2 up to 0.5 m/s, never slowing (turns, goal ignored); the polyline kept
// 0.18 m from walls/furniture. Reports the best closest approach per winding sign.
// --no-ramp: at 0.5 m/s from the first instant, as the world allows (it has no acceleration
// limit; the demonstrations' driving model has one).
#include <cmath>
#include <cstdio>
#include <string>
#include "demos/demos.h"
#include "world2d/world2d.h"
using world2d::Vec2;
int main(int argc, char** argv) {
  const bool ramp = !(argc > 1 && std::string(argv[1]) == "--no-ramp");
  const int first = ramp ? 1 : 2;
  auto scene = world2d::load_scene_by_name("experiments/scenes", argv[first]);
  for (int i = first + 1; i < argc; ++i) {
    auto d = demos::load_demonstration(argv[i]);
    Vec2 S = d.path.points().front(), G = d.path.points().back();
    double best[2] = {0, 0}; Vec2 bw[2][2]; double bd[2] = {0, 0};
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (auto& c : scene.outline) { xmin = std::min(xmin, c.x); xmax = std::max(xmax, c.x); ymin = std::min(ymin, c.y); ymax = std::max(ymax, c.y); }
    { double bx0 = std::min(S.x, G.x) - 1.2, bx1 = std::max(S.x, G.x) + 1.2, by0 = std::min(S.y, G.y) - 1.2, by1 = std::max(S.y, G.y) + 1.2;
      xmin = std::max(xmin, bx0); xmax = std::min(xmax, bx1); ymin = std::max(ymin, by0); ymax = std::min(ymax, by1); }
    std::vector<Vec2> free;
    for (double x = xmin; x <= xmax; x += 0.2) for (double y = ymin; y <= ymax; y += 0.2)
      if (world2d::distance_to_obstacles(scene, {x, y}) > 0.2) free.push_back({x, y});
    auto seg_ok = [&](Vec2 a, Vec2 b) { double L = std::hypot(b.x - a.x, b.y - a.y); int n = std::max(1, int(L / 0.05));
      for (int k = 0; k <= n; ++k) { Vec2 p{a.x + (b.x - a.x) * k / n, a.y + (b.y - a.y) * k / n}; if (world2d::distance_to_obstacles(scene, p) <= 0.19) return false; } return true; };
    std::vector<Vec2> W1 = free;
    for (double D = 0; D <= 6.0; D += 0.5)
    for (size_t a = 0; a < W1.size(); a += 1) for (size_t b = 0; b < W1.size(); b += 3) {
      std::vector<Vec2> P{S, W1[a], W1[b], G};
      bool ok = true; for (int k = 0; k < 3 && ok; ++k) ok = seg_ok(P[k], P[k + 1]);
      if (!ok) continue;
      std::vector<double> cum{0}; for (int k = 0; k < 3; ++k) cum.push_back(cum.back() + std::hypot(P[k+1].x - P[k].x, P[k+1].y - P[k].y));
      if (cum.back() > 8.0) continue;
      double closest = 1e9, wind = 0, prev = NAN;
      for (double t = 0; t <= 15; t += 0.05) {
        double tt = std::max(0.0, t - D), s = !ramp ? 0.5 * tt : tt < 1 ? 0.25 * tt * tt : 0.25 + 0.5 * (tt - 1);
        s = std::min(s, cum.back());
        int k = 0; while (k < 2 && s > cum[k + 1]) ++k;
        double u = (s - cum[k]) / std::max(1e-9, cum[k + 1] - cum[k]);
        Vec2 r{P[k].x + (P[k+1].x - P[k].x) * u, P[k].y + (P[k+1].y - P[k].y) * u};
        Vec2 h = d.human->position_at(t);
        closest = std::min(closest, std::hypot(r.x - h.x, r.y - h.y));
        double ang = std::atan2(r.y - h.y, r.x - h.x);
        if (!std::isnan(prev)) { double da = ang - prev; while (da > M_PI) da -= 2 * M_PI; while (da < -M_PI) da += 2 * M_PI; wind += da; }
        prev = ang;
        if (s >= cum.back()) break;
      }
      int side = wind > 0 ? 0 : 1;  // 0: person left (ccw), 1: right
      if (std::abs(wind) > 0.5 && closest > best[side]) { best[side] = closest; bw[side][0] = W1[a]; bw[side][1] = W1[b]; bd[side] = D; }
    }
    for (int s = 0; s < 2; ++s) std::printf("%s: %s best closest %.2f via (%.1f,%.1f) (%.1f,%.1f) delay %.1f\n", argv[i], s ? "right" : "left ", best[s], bw[s][0].x, bw[s][0].y, bw[s][1].x, bw[s][1].y, bd[s]);
  }
}
