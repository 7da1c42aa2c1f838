// A picture per scenario, to see that a demonstration shows what it says.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "demos/demos.h"
#include "vec.h"

namespace demos {

namespace {

constexpr double kPxPerM = 110.0;
constexpr double kMarginPx = 40.0;
constexpr double kTitlePx = 56.0;

struct Frame {
  double x0 = 0.0, y1 = 0.0;
  double X(double x) const { return kMarginPx + (x - x0) * kPxPerM; }
  double Y(double y) const { return kTitlePx + kMarginPx + (y1 - y) * kPxPerM; }
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string points_attr(const Frame& f, const std::vector<Vec2>& pts) {
  std::string s;
  for (const Vec2& p : pts) s += num(f.X(p.x)) + "," + num(f.Y(p.y)) + " ";
  return s;
}

}  // namespace

std::string scenario_svg(const world2d::Scene& scene, const std::string& title,
                         const std::vector<Demonstration>& demos, const std::vector<DrivenDemonstration>& driven) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto* list : {&scene.walls, &scene.furniture}) {
    for (const auto& b : *list) {
      for (const Vec2& p : b.footprint) {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
      }
    }
  }
  for (const Vec2& p : scene.outline) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  const Frame f{x0, y1};
  const double W = 2 * kMarginPx + (x1 - x0) * kPxPerM, H = kTitlePx + 2 * kMarginPx + (y1 - y0) * kPxPerM;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << num(W) << "\" height=\"" << num(H)
    << "\" viewBox=\"0 0 " << num(W) << " " << num(H) << "\" font-family=\"sans-serif\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  o << "<text x=\"" << kMarginPx << "\" y=\"24\" font-size=\"17\" font-weight=\"bold\">" << escape(title) << "</text>\n";
  o << "<text x=\"" << kMarginPx << "\" y=\"44\" font-size=\"12\">scene " << escape(scene.name)
    << ": drawn path (orange, dots = control points), driven (blue), start (black), goal (star), human (red; "
       "walking: 1 s ticks, hollow = start, filled = where closest to the robot, blue ring)</text>\n";
  o << "<polygon points=\"" << points_attr(f, scene.outline) << "\" fill=\"#f3f3f0\" stroke=\"none\"/>\n";
  for (const auto& r : scene.rooms) {
    double cx = 0, cy = 0;
    for (const Vec2& p : r.area) cx += p.x, cy += p.y;
    cx /= static_cast<double>(r.area.size()), cy /= static_cast<double>(r.area.size());
    o << "<text x=\"" << num(f.X(cx)) << "\" y=\"" << num(f.Y(cy)) << "\" font-size=\"13\" fill=\"#bbbbbb\" "
      << "text-anchor=\"middle\">" << escape(r.name) << "</text>\n";
  }
  for (const auto& b : scene.walls) {
    o << "<polygon points=\"" << points_attr(f, b.footprint) << "\" fill=\"#555555\"/>\n";
  }
  for (const auto& b : scene.furniture) {
    o << "<polygon points=\"" << points_attr(f, b.footprint)
      << "\" fill=\"#dcc7a1\" stroke=\"#8a7350\" stroke-width=\"1\"/>\n";
    double cx = 0, cy = 0;
    for (const Vec2& p : b.footprint) cx += p.x, cy += p.y;
    cx /= static_cast<double>(b.footprint.size()), cy /= static_cast<double>(b.footprint.size());
    o << "<text x=\"" << num(f.X(cx)) << "\" y=\"" << num(f.Y(cy) + 4) << "\" font-size=\"11\" fill=\"#5a4a30\" "
      << "text-anchor=\"middle\">" << escape(b.name) << "</text>\n";
  }
  for (const auto& d : scene.doors) {
    o << "<circle cx=\"" << num(f.X(d.center.x)) << "\" cy=\"" << num(f.Y(d.center.y))
      << "\" r=\"3\" fill=\"#3a9a3a\"/>\n";
  }
  for (size_t i = 0; i < demos.size(); ++i) {
    const Demonstration& d = demos[i];
    if (d.static_human) {
      o << "<circle cx=\"" << num(f.X(d.static_human->x)) << "\" cy=\"" << num(f.Y(d.static_human->y)) << "\" r=\""
        << num(world2d::kHumanRadius_m * kPxPerM) << "\" fill=\"#d62728\" fill-opacity=\"0.35\" stroke=\"#d62728\"/>\n";
    } else {
      std::vector<Vec2> line;
      for (double t = 0.0; t <= d.human->end_s() + 1e-9; t += 0.05) line.push_back(d.human->position_at(t));
      o << "<polyline points=\"" << points_attr(f, line)
        << "\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"2\" stroke-opacity=\"0.7\"/>\n";
      for (double t = 1.0; t < d.human->end_s(); t += 1.0) {
        const Vec2 p = d.human->position_at(t);
        o << "<circle cx=\"" << num(f.X(p.x)) << "\" cy=\"" << num(f.Y(p.y)) << "\" r=\"2.5\" fill=\"#d62728\"/>\n";
      }
      const Vec2 p0 = d.human->position_at(0.0);
      o << "<circle cx=\"" << num(f.X(p0.x)) << "\" cy=\"" << num(f.Y(p0.y)) << "\" r=\""
        << num(world2d::kHumanRadius_m * kPxPerM) << "\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"1.5\"/>\n";
    }
  }
  for (size_t i = 0; i < demos.size(); ++i) {
    const Demonstration& d = demos[i];
    o << "<polyline points=\"" << points_attr(f, d.path.sampled(0.02))
      << "\" fill=\"none\" stroke=\"#f28e2b\" stroke-width=\"4\" stroke-opacity=\"0.75\"/>\n";
    for (const Vec2& p : d.path.points()) {
      o << "<circle cx=\"" << num(f.X(p.x)) << "\" cy=\"" << num(f.Y(p.y)) << "\" r=\"3\" fill=\"#b35806\"/>\n";
    }
    if (i < driven.size()) {
      std::vector<Vec2> line;
      const Pose2 s = d.start_pose();
      line.push_back({s.x, s.y});
      for (const auto& st : driven[i].steps) line.push_back({st.robot_after.x, st.robot_after.y});
      o << "<polyline points=\"" << points_attr(f, line)
        << "\" fill=\"none\" stroke=\"#1f5fb4\" stroke-width=\"1.6\"/>\n";
    }
    // Where robot and walking human were closest: shows who gave way to whom.
    if (i < driven.size() && d.human && !driven[i].steps.empty()) {
      const DrivenStep* best = &driven[i].steps.front();
      for (const auto& st : driven[i].steps) {
        if (norm(Vec2{st.robot_after.x, st.robot_after.y} - st.human_after) <
            norm(Vec2{best->robot_after.x, best->robot_after.y} - best->human_after)) {
          best = &st;
        }
      }
      o << "<circle cx=\"" << num(f.X(best->human_after.x)) << "\" cy=\"" << num(f.Y(best->human_after.y)) << "\" r=\""
        << num(world2d::kHumanRadius_m * kPxPerM) << "\" fill=\"#d62728\" fill-opacity=\"0.3\"/>\n";
      o << "<circle cx=\"" << num(f.X(best->robot_after.x)) << "\" cy=\"" << num(f.Y(best->robot_after.y)) << "\" r=\""
        << num(world2d::kRobotRadius_m * kPxPerM) << "\" fill=\"none\" stroke=\"#1f5fb4\" stroke-width=\"1.2\"/>\n";
      o << "<text x=\"" << num(f.X(best->human_after.x) + 16) << "\" y=\"" << num(f.Y(best->human_after.y) - 14)
        << "\" font-size=\"10\" fill=\"#d62728\">t=" << num(best->t_s + world2d::kControlDt_s) << " s</text>\n";
    }
    const Pose2 s = d.start_pose();
    o << "<circle cx=\"" << num(f.X(s.x)) << "\" cy=\"" << num(f.Y(s.y)) << "\" r=\"5\" fill=\"black\"/>\n";
    const Vec2 g = d.goal();
    std::string star;
    for (int k = 0; k < 10; ++k) {
      const double a = std::numbers::pi / 2 + k * std::numbers::pi / 5, r = k % 2 == 0 ? 9.0 : 4.0;
      star += num(f.X(g.x) + r * std::cos(a)) + "," + num(f.Y(g.y) - r * std::sin(a)) + " ";
    }
    o << "<polygon points=\"" << star << "\" fill=\"#1f5fb4\" stroke=\"black\" stroke-width=\"0.6\"/>\n";
  }
  // A 1 m scale bar.
  o << "<line x1=\"" << num(W - kMarginPx - kPxPerM) << "\" y1=\"" << num(H - 14) << "\" x2=\"" << num(W - kMarginPx)
    << "\" y2=\"" << num(H - 14) << "\" stroke=\"black\" stroke-width=\"2\"/>\n";
  o << "<text x=\"" << num(W - kMarginPx - kPxPerM / 2) << "\" y=\"" << num(H - 19)
    << "\" font-size=\"11\" text-anchor=\"middle\">1 m</text>\n";
  o << "</svg>\n";
  return o.str();
}

void write_file_atomically(const std::string& path, const std::string& content) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open '" + tmp + "' for writing");
    out << content;
    out.flush();
    if (!out) throw std::runtime_error(path + ": writing '" + tmp + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot rename '" + tmp + "': " + ec.message());
}

}  // namespace demos
