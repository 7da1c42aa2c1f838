// Free-space grid and A* (used by the human's path, start/goal checks and the
// scripted controller).
#include <algorithm>
#include <cmath>
#include <queue>

#include "geometry.h"
#include "world2d/world2d.h"

namespace world2d {

using namespace geom;

OccupancyGrid OccupancyGrid::build(const Scene& scene, double inflation_m, double resolution_m) {
  if (!(resolution_m > 0.0)) throw std::invalid_argument("OccupancyGrid: resolution must be > 0");
  if (scene.outline.size() < 3) throw std::invalid_argument("OccupancyGrid: scene has no outline");
  OccupancyGrid g;
  g.resolution_m_ = resolution_m;
  g.inflation_m_ = inflation_m;
  const Aabb b = bounds(scene.outline);
  g.origin_ = b.lo;
  g.width_ = static_cast<int>(std::ceil((b.hi.x - b.lo.x) / resolution_m));
  g.height_ = static_cast<int>(std::ceil((b.hi.y - b.lo.y) / resolution_m));
  g.free_.assign(static_cast<size_t>(g.width_) * g.height_, 0);
  for (int iy = 0; iy < g.height_; ++iy) {
    for (int ix = 0; ix < g.width_; ++ix) {
      const Vec2 c = g.center_of({ix, iy});
      if (inside_strict(scene.outline, c) && distance_to_boundary(scene.outline, c) > inflation_m) {
        g.free_[static_cast<size_t>(iy) * g.width_ + ix] = 1;
      }
    }
  }
  for (const auto* list : {&scene.walls, &scene.furniture}) {
    for (const Block& blk : *list) {
      const Aabb bb = bounds(blk.footprint);
      const GridCell lo = g.cell_of({bb.lo.x - inflation_m, bb.lo.y - inflation_m});
      const GridCell hi = g.cell_of({bb.hi.x + inflation_m, bb.hi.y + inflation_m});
      for (int iy = std::max(0, lo.iy); iy <= std::min(g.height_ - 1, hi.iy); ++iy) {
        for (int ix = std::max(0, lo.ix); ix <= std::min(g.width_ - 1, hi.ix); ++ix) {
          uint8_t& cell = g.free_[static_cast<size_t>(iy) * g.width_ + ix];
          if (cell != 0 && distance_to_solid(blk.footprint, g.center_of({ix, iy})) <= inflation_m) {
            cell = 0;
          }
        }
      }
    }
  }
  return g;
}

GridCell OccupancyGrid::cell_of(Vec2 p) const {
  return {static_cast<int>(std::floor((p.x - origin_.x) / resolution_m_)),
          static_cast<int>(std::floor((p.y - origin_.y) / resolution_m_))};
}

Vec2 OccupancyGrid::center_of(GridCell c) const {
  return {origin_.x + (c.ix + 0.5) * resolution_m_, origin_.y + (c.iy + 0.5) * resolution_m_};
}

void OccupancyGrid::block_disc(Vec2 center, double radius_m) {
  const GridCell lo = cell_of({center.x - radius_m, center.y - radius_m});
  const GridCell hi = cell_of({center.x + radius_m, center.y + radius_m});
  for (int iy = std::max(0, lo.iy); iy <= std::min(height_ - 1, hi.iy); ++iy) {
    for (int ix = std::max(0, lo.ix); ix <= std::min(width_ - 1, hi.ix); ++ix) {
      if (norm(center_of({ix, iy}) - center) <= radius_m) {
        free_[static_cast<size_t>(iy) * width_ + ix] = 0;
      }
    }
  }
}

std::optional<GridCell> OccupancyGrid::nearest_free(Vec2 p, double max_distance_m) const {
  const GridCell c = cell_of(p);
  if (is_free(c)) return c;
  const int r = static_cast<int>(std::ceil(max_distance_m / resolution_m_));
  std::optional<GridCell> best;
  double best_d = max_distance_m;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const GridCell q{c.ix + dx, c.iy + dy};
      if (!is_free(q)) continue;
      const double d = norm(center_of(q) - p);
      if (d <= best_d) {
        if (!best || d < best_d) best = q;
        best_d = d;
      }
    }
  }
  return best;
}

std::vector<GridCell> astar(const OccupancyGrid& grid, GridCell from, GridCell to,
                            double max_length_m) {
  if (!grid.is_free(from) || !grid.is_free(to)) return {};
  const int w = grid.width();
  const size_t n = static_cast<size_t>(w) * grid.height();
  auto index = [w](GridCell c) { return static_cast<int>(c.iy) * w + c.ix; };
  const double kDiag = std::sqrt(2.0);
  auto h = [&](GridCell c) {
    const double dx = std::abs(c.ix - to.ix), dy = std::abs(c.iy - to.iy);
    return (dx + dy) + (kDiag - 2.0) * std::min(dx, dy);
  };
  std::vector<double> g(n, 1e300);
  std::vector<int> parent(n, -1);
  std::vector<uint8_t> closed(n, 0);
  // (f, cell index): ties resolve by index, so the result is deterministic.
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  g[index(from)] = 0.0;
  open.emplace(h(from), index(from));
  const int goal = index(to);
  const double max_cost = max_length_m / grid.resolution_m();
  while (!open.empty()) {
    const int cur = open.top().second;
    open.pop();
    if (closed[cur]) continue;
    closed[cur] = 1;
    if (cur == goal) break;
    const GridCell c{cur % w, cur / w};
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const GridCell q{c.ix + dx, c.iy + dy};
        if (!grid.is_free(q)) continue;
        if (dx != 0 && dy != 0 &&
            (!grid.is_free({c.ix + dx, c.iy}) || !grid.is_free({c.ix, c.iy + dy}))) {
          continue;
        }
        const int qi = index(q);
        if (closed[qi]) continue;
        const double ng = g[cur] + ((dx != 0 && dy != 0) ? kDiag : 1.0);
        if (ng < g[qi] && ng + h(q) <= max_cost) {
          g[qi] = ng;
          parent[qi] = cur;
          open.emplace(ng + h(q), qi);
        }
      }
    }
  }
  if (!closed[goal]) return {};
  std::vector<GridCell> path;
  for (int i = goal; i != -1; i = parent[i]) path.push_back({i % w, i / w});
  std::reverse(path.begin(), path.end());
  return path;
}

namespace {
bool line_of_sight(const OccupancyGrid& grid, Vec2 a, Vec2 b) {
  const double len = norm(b - a);
  const int steps = std::max(1, static_cast<int>(std::ceil(len / (0.25 * grid.resolution_m()))));
  for (int i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) / steps;
    if (!grid.is_free_at(a + t * (b - a))) return false;
  }
  return true;
}
}  // namespace

std::vector<Vec2> plan_path(const OccupancyGrid& grid, Vec2 from, Vec2 to, double max_length_m) {
  const auto a = grid.nearest_free(from, 0.5);
  const auto b = grid.nearest_free(to, 0.5);
  if (!a || !b) return {};
  const std::vector<GridCell> cells = astar(grid, *a, *b, max_length_m);
  if (cells.empty()) return {};
  std::vector<Vec2> pts;
  pts.reserve(cells.size());
  for (const GridCell& c : cells) pts.push_back(grid.center_of(c));
  std::vector<Vec2> out{from};
  size_t i = 0;
  while (i + 1 < pts.size()) {
    size_t j = i + 1;
    while (j + 1 < pts.size() && line_of_sight(grid, pts[i], pts[j + 1])) ++j;
    out.push_back(pts[j]);
    i = j;
  }
  if (norm(out.back() - to) > 1e-9) {
    if (out.size() > 1 && norm(out.back() - to) < grid.resolution_m()) out.back() = to;
    else out.push_back(to);
  }
  return out;
}

}  // namespace world2d
