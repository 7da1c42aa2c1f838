#include "images.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <stdexcept>

#include <spng.h>

namespace runner {
namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

void RgbImage::set(int x, int y, uint8_t r, uint8_t g, uint8_t b) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  uint8_t* p = &rgb[(size_t(y) * size_t(width) + size_t(x)) * 3];
  p[0] = r, p[1] = g, p[2] = b;
}

std::string encode_png(const RgbImage& img) {
  // libspng with its defaults: zlib's default level, a filter chosen per row.
  std::unique_ptr<spng_ctx, void (*)(spng_ctx*)> ctx(spng_ctx_new(SPNG_CTX_ENCODER), spng_ctx_free);
  if (!ctx) throw std::runtime_error("PNG encoder: out of memory");
  auto check = [](int rc) {
    if (rc != 0) throw std::runtime_error(std::string("PNG encoder: ") + spng_strerror(rc));
  };
  check(spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1));
  spng_ihdr ihdr{};
  ihdr.width = uint32_t(img.width);
  ihdr.height = uint32_t(img.height);
  ihdr.bit_depth = 8;
  ihdr.color_type = SPNG_COLOR_TYPE_TRUECOLOR;
  check(spng_set_ihdr(ctx.get(), &ihdr));
  check(spng_encode_image(ctx.get(), img.rgb.data(), img.rgb.size(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE));
  size_t size = 0;
  int error = 0;
  std::unique_ptr<void, void (*)(void*)> png(spng_get_png_buffer(ctx.get(), &size, &error), std::free);
  check(error);
  return std::string(static_cast<const char*>(png.get()), size);
}

RgbImage depth_mosaic(const std::vector<std::vector<float>>& frames, int w, int h, float max_range_m,
                      int columns) {
  const int n = int(frames.size());
  const int cols = std::max(1, std::min(columns, n));
  const int rows = std::max(1, (n + cols - 1) / cols);
  const int gap = 2;
  RgbImage img(cols * (w + gap) - gap, rows * (h + gap) - gap);
  std::fill(img.rgb.begin(), img.rgb.end(), uint8_t(255));
  for (int i = 0; i < n; ++i) {
    const int ox = (i % cols) * (w + gap), oy = (i / cols) * (h + gap);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float d = frames[size_t(i)][size_t(y) * size_t(w) + size_t(x)];
        if (d <= 0.0f) {
          img.set(ox + x, oy + y, 255, 0, 255);
          continue;
        }
        const float t = std::clamp(1.0f - d / max_range_m, 0.0f, 1.0f);
        // A warm ramp: near is bright yellow, far is dark blue.
        img.set(ox + x, oy + y, uint8_t(255 * t), uint8_t(220 * t * t), uint8_t(60 + 120 * (1 - t)));
      }
    }
  }
  return img;
}

namespace {

// Where the floor plan goes on the page: world metres to SVG pixels (world y
// is up, SVG y down), the title band above the plan, the legend below it.
struct PlanFrame {
  double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
  double scale = 80.0;    // pixels per metre
  double top = 40.0;      // the title band
  double width = 0, plan_bottom = 0, height = 0;
  std::string X(double x) const { return fmt((x - x0) * scale); }
  std::string Y(double y) const { return fmt((y1 - y) * scale + top); }
  std::string points(const std::vector<world2d::Vec2>& pts) const {
    std::string s;
    for (const auto& p : pts) s += X(p.x) + "," + Y(p.y) + " ";
    return s;
  }
};

PlanFrame plan_frame(const world2d::Scene& scene) {
  PlanFrame f;
  double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  auto grow = [&](const world2d::Vec2& p) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  };
  for (const auto& b : scene.walls) for (const auto& p : b.footprint) grow(p);
  for (const auto& r : scene.rooms) for (const auto& p : r.area) grow(p);
  if (x0 > x1) x0 = y0 = 0, x1 = y1 = 1;
  const double margin = 0.3;
  f.x0 = x0 - margin, f.y0 = y0 - margin, f.x1 = x1 + margin, f.y1 = y1 + margin;
  f.width = (f.x1 - f.x0) * f.scale;
  f.plan_bottom = (f.y1 - f.y0) * f.scale + f.top;
  return f;
}

// A text's width in pixels, generously (sans-serif letters are ~0.55 em on
// average): labels are placed so that this width stays on the page.
double text_width(const std::string& text, double font_size) { return 0.6 * font_size * double(text.size()); }

// A text centred on x, moved inwards where it would run off the page.
std::string centred_text(double x, const std::string& y, const std::string& text, double font_size,
                         double page_width, const std::string& fill) {
  const double half = text_width(text, font_size) / 2 + 2;
  const double cx = std::clamp(x, half, std::max(half, page_width - half));
  return "<text x=\"" + fmt(cx) + "\" y=\"" + y + "\" font-size=\"" + fmt(font_size) +
         "\" text-anchor=\"middle\" fill=\"" + fill + "\">" + xml_escape(text) + "</text>\n";
}

std::string scene_svg(const world2d::Scene& scene, const PlanFrame& f) {
  std::string svg;
  for (const auto& r : scene.rooms) svg += "<polygon points=\"" + f.points(r.area) + "\" fill=\"#f4f1ea\" stroke=\"none\"/>\n";
  for (const auto& fu : scene.furniture) {
    svg += "<polygon points=\"" + f.points(fu.footprint) + "\" fill=\"#c9a77c\" stroke=\"#8a6a44\" stroke-width=\"1\"/>\n";
  }
  for (const auto& w : scene.walls) svg += "<polygon points=\"" + f.points(w.footprint) + "\" fill=\"#555\" stroke=\"none\"/>\n";
  return svg;
}

// Labels after the shapes, so nothing covers them; one per furniture name and place.
std::string labels_svg(const world2d::Scene& scene, const PlanFrame& f) {
  std::string svg;
  for (const auto& fu : scene.furniture) {
    double cx = 0, cy = 0;
    for (const auto& p : fu.footprint) cx += p.x, cy += p.y;
    cx /= double(fu.footprint.size()), cy /= double(fu.footprint.size());
    svg += centred_text((cx - f.x0) * f.scale, f.Y(cy), fu.name, 10, f.width, "#4a3520");
  }
  for (const auto& r : scene.rooms) {
    double cx = 0, top = -1e9;
    for (const auto& p : r.area) cx += p.x, top = std::max(top, p.y);
    cx /= double(r.area.size());
    svg += centred_text((cx - f.x0) * f.scale, f.Y(top - 0.25), r.name, 12, f.width, "#999");
  }
  return svg;
}

std::string start_svg(const PlanFrame& f, const world2d::Vec2& p) {
  return "<circle cx=\"" + f.X(p.x) + "\" cy=\"" + f.Y(p.y) + "\" r=\"4\" fill=\"black\"/>\n";
}

// The goal: a five-pointed star of outer radius r_m.
std::string goal_svg(const PlanFrame& f, const world2d::Vec2& g, double r_m = 0.17) {
  std::string star;
  for (int k = 0; k < 10; ++k) {
    const double a = M_PI / 2 + k * M_PI / 5, r = (k % 2 ? r_m * 0.41 : r_m);
    star += f.X(g.x + r * std::cos(a)) + "," + f.Y(g.y + r * std::sin(a)) + " ";
  }
  return "<polygon points=\"" + star + "\" fill=\"#4e79a7\" stroke=\"#1f3b5a\"/>\n";
}

std::string human_svg(const PlanFrame& f, const std::vector<world2d::Vec2>& human) {
  if (human.size() == 1) {
    return "<circle cx=\"" + f.X(human[0].x) + "\" cy=\"" + f.Y(human[0].y) + "\" r=\"" + fmt(0.25 * f.scale) +
           "\" fill=\"#e15759\" fill-opacity=\"0.6\"/>\n";
  }
  if (human.empty()) return "";
  const auto& e = human.back();
  return "<polyline points=\"" + f.points(human) +
         "\" fill=\"none\" stroke=\"#e15759\" stroke-width=\"2\" stroke-dasharray=\"6 3\"/>\n" +
         "<circle cx=\"" + f.X(e.x) + "\" cy=\"" + f.Y(e.y) + "\" r=\"4\" fill=\"#e15759\"/>\n";
}

std::string plot_svg(const TrajectoryPlot& p, const PlanFrame& f) {
  std::string svg = human_svg(f, p.human);
  svg += "<polyline points=\"" + f.points(p.robot) + "\" fill=\"none\" stroke=\"#4e79a7\" stroke-width=\"2\"/>\n";
  // Where the human was in view, the robot's path is drawn over in red.
  for (size_t i = 1; i < p.robot.size() && i < p.human_in_view.size(); ++i) {
    if (!p.human_in_view[i]) continue;
    svg += "<line x1=\"" + f.X(p.robot[i - 1].x) + "\" y1=\"" + f.Y(p.robot[i - 1].y) + "\" x2=\"" + f.X(p.robot[i].x) +
           "\" y2=\"" + f.Y(p.robot[i].y) + "\" stroke=\"#e15759\" stroke-width=\"3\" stroke-opacity=\"0.7\"/>\n";
  }
  svg += start_svg(f, p.start) + goal_svg(f, p.goal);
  if (!p.label.empty()) {
    // Beside the start, on whichever side keeps it on the page.
    const double x = (p.start.x + 0.1 - f.x0) * f.scale;
    const bool fits = x + text_width(p.label, 10) <= f.width - 2;
    svg += "<text x=\"" + fmt(fits ? x : (p.start.x - 0.1 - f.x0) * f.scale) + "\" y=\"" + f.Y(p.start.y + 0.1) +
           "\" font-size=\"10\" text-anchor=\"" + (fits ? "start" : "end") + "\">" + xml_escape(p.label) + "</text>\n";
  }
  return svg;
}

// One legend entry: its symbol drawn in a 24 x 12 px box at (x, y), and its name.
struct LegendEntry {
  std::string name;
  std::string (*symbol)(double x, double y);
};

std::string legend_line(double x, double y, const char* style) {
  return "<line x1=\"" + fmt(x) + "\" y1=\"" + fmt(y + 6) + "\" x2=\"" + fmt(x + 24) + "\" y2=\"" + fmt(y + 6) + "\" " +
         style + "/>\n";
}

const std::vector<LegendEntry>& legend_entries() {
  static const std::vector<LegendEntry> entries = {
      {"robot", [](double x, double y) { return legend_line(x, y, "stroke=\"#4e79a7\" stroke-width=\"2\""); }},
      {"robot, human in view",
       [](double x, double y) { return legend_line(x, y, "stroke=\"#e15759\" stroke-width=\"3\" stroke-opacity=\"0.7\""); }},
      {"human (walk, end)",
       [](double x, double y) {
         return legend_line(x, y, "stroke=\"#e15759\" stroke-width=\"2\" stroke-dasharray=\"6 3\"") + "<circle cx=\"" +
                fmt(x + 22) + "\" cy=\"" + fmt(y + 6) + "\" r=\"4\" fill=\"#e15759\"/>\n";
       }},
      {"human (static)",
       [](double x, double y) {
         return "<circle cx=\"" + fmt(x + 12) + "\" cy=\"" + fmt(y + 6) + "\" r=\"6\" fill=\"#e15759\" fill-opacity=\"0.6\"/>\n";
       }},
      {"start", [](double x, double y) { return "<circle cx=\"" + fmt(x + 12) + "\" cy=\"" + fmt(y + 6) + "\" r=\"4\" fill=\"black\"/>\n"; }},
      {"goal",
       [](double x, double y) {
         PlanFrame unit;  // a frame whose metre is the legend's pixel
         unit.scale = 1, unit.top = 0, unit.y1 = 0, unit.x0 = 0;
         return goal_svg(unit, {x + 12, -(y + 6)}, 7.0);
       }},
      {"furniture",
       [](double x, double y) {
         return "<rect x=\"" + fmt(x + 4) + "\" y=\"" + fmt(y) + "\" width=\"16\" height=\"12\" fill=\"#c9a77c\" stroke=\"#8a6a44\"/>\n";
       }},
      {"wall", [](double x, double y) { return "<rect x=\"" + fmt(x + 4) + "\" y=\"" + fmt(y + 3) + "\" width=\"16\" height=\"6\" fill=\"#555\"/>\n"; }},
      {"demonstration",
       [](double x, double y) { return legend_line(x, y, "stroke=\"#f28e2b\" stroke-width=\"4\" stroke-opacity=\"0.8\""); }},
  };
  return entries;
}

// The legend below the plan, wrapped into rows that fit the page, and the
// 1 m scale bar; sets the page height.
std::string legend_svg(PlanFrame& f, bool demonstration) {
  const double row_h = 18, font = 11, left = 10;
  std::string svg;
  double x = left, y = f.plan_bottom + 10;
  for (const LegendEntry& e : legend_entries()) {
    if (e.name == "demonstration" && !demonstration) continue;
    const double w = 30 + text_width(e.name, font) + 14;
    if (x > left && x + w > f.width - 10) x = left, y += row_h;
    svg += e.symbol(x, y);
    svg += "<text x=\"" + fmt(x + 30) + "\" y=\"" + fmt(y + 10) + "\" font-size=\"" + fmt(font) + "\">" + xml_escape(e.name) +
           "</text>\n";
    x += w;
  }
  y += row_h;
  svg += "<line x1=\"" + fmt(f.width - 20 - f.scale) + "\" y1=\"" + fmt(y + 10) + "\" x2=\"" + fmt(f.width - 20) + "\" y2=\"" +
         fmt(y + 10) + "\" stroke=\"black\" stroke-width=\"2\"/>\n";
  svg += "<text x=\"" + fmt(f.width - 20 - f.scale / 2) + "\" y=\"" + fmt(y + 6) +
         "\" font-size=\"10\" text-anchor=\"middle\">1 m</text>\n";
  f.height = y + 18;
  return svg;
}

}  // namespace

std::string floorplan_svg(const world2d::Scene& scene, const std::vector<TrajectoryPlot>& plots,
                          const std::string& title, const std::vector<world2d::Vec2>& demonstration) {
  PlanFrame f = plan_frame(scene);
  // The page is at least as wide as the title and a legend row need.
  f.width = std::max({f.width, text_width(title, 16) + 20, 260.0});
  std::string body = scene_svg(scene, f) + labels_svg(scene, f);
  if (!demonstration.empty()) {
    body += "<polyline points=\"" + f.points(demonstration) +
            "\" fill=\"none\" stroke=\"#f28e2b\" stroke-width=\"4\" stroke-opacity=\"0.8\"/>\n";
  }
  for (const auto& p : plots) body += plot_svg(p, f);
  body += legend_svg(f, !demonstration.empty());
  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt(f.width) + "\" height=\"" +
                    fmt(f.height) + "\" viewBox=\"0 0 " + fmt(f.width) + " " + fmt(f.height) +
                    "\" font-family=\"sans-serif\">\n";
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg += "<text x=\"10\" y=\"24\" font-size=\"16\">" + xml_escape(title) + "</text>\n";
  return svg + body + "</svg>\n";
}

}  // namespace runner
