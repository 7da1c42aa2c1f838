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

std::string floorplan_svg(const world2d::Scene& scene, const std::vector<TrajectoryPlot>& plots,
                          const std::string& title, const std::vector<world2d::Vec2>& demonstration) {
  double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  auto grow = [&](const world2d::Vec2& p) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  };
  for (const auto& b : scene.walls) for (const auto& p : b.footprint) grow(p);
  for (const auto& r : scene.rooms) for (const auto& p : r.area) grow(p);
  if (x0 > x1) x0 = y0 = 0, x1 = y1 = 1;
  const double margin = 0.3, scale = 80.0;  // pixels per metre
  x0 -= margin, y0 -= margin, x1 += margin, y1 += margin;
  const double width = (x1 - x0) * scale, height = (y1 - y0) * scale + 40;
  // World y is up; SVG y is down: flip inside one group.
  auto X = [&](double x) { return fmt((x - x0) * scale); };
  auto Y = [&](double y) { return fmt((y1 - y) * scale + 40); };
  auto points = [&](const std::vector<world2d::Vec2>& pts) {
    std::string s;
    for (const auto& p : pts) s += X(p.x) + "," + Y(p.y) + " ";
    return s;
  };

  std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fmt(width) + "\" height=\"" +
                    fmt(height) + "\" viewBox=\"0 0 " + fmt(width) + " " + fmt(height) +
                    "\" font-family=\"sans-serif\">\n";
  svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  svg += "<text x=\"10\" y=\"24\" font-size=\"16\">" + xml_escape(title) + "</text>\n";
  for (const auto& r : scene.rooms) {
    svg += "<polygon points=\"" + points(r.area) + "\" fill=\"#f4f1ea\" stroke=\"none\"/>\n";
  }
  for (const auto& f : scene.furniture) {
    svg += "<polygon points=\"" + points(f.footprint) + "\" fill=\"#c9a77c\" stroke=\"#8a6a44\" stroke-width=\"1\"/>\n";
  }
  for (const auto& w : scene.walls) {
    svg += "<polygon points=\"" + points(w.footprint) + "\" fill=\"#555\" stroke=\"none\"/>\n";
  }
  // Labels last, so nothing covers them; one label per furniture name and place.
  for (const auto& f : scene.furniture) {
    double cx = 0, cy = 0;
    for (const auto& p : f.footprint) cx += p.x, cy += p.y;
    cx /= double(f.footprint.size()), cy /= double(f.footprint.size());
    svg += "<text x=\"" + X(cx) + "\" y=\"" + Y(cy) + "\" font-size=\"10\" text-anchor=\"middle\" fill=\"#4a3520\">" +
           xml_escape(f.name) + "</text>\n";
  }
  for (const auto& r : scene.rooms) {
    double cx = 0, top = -1e9;
    for (const auto& p : r.area) cx += p.x, top = std::max(top, p.y);
    cx /= double(r.area.size());
    svg += "<text x=\"" + X(cx) + "\" y=\"" + Y(top - 0.25) + "\" font-size=\"12\" text-anchor=\"middle\" fill=\"#999\">" +
           xml_escape(r.name) + "</text>\n";
  }
  if (!demonstration.empty()) {
    svg += "<polyline points=\"" + points(demonstration) +
           "\" fill=\"none\" stroke=\"#f28e2b\" stroke-width=\"4\" stroke-opacity=\"0.8\"/>\n";
  }
  for (const auto& p : plots) {
    if (p.human.size() == 1) {
      svg += "<circle cx=\"" + X(p.human[0].x) + "\" cy=\"" + Y(p.human[0].y) + "\" r=\"" + fmt(0.25 * scale) +
             "\" fill=\"#e15759\" fill-opacity=\"0.6\"/>\n";
    } else if (p.human.size() > 1) {
      svg += "<polyline points=\"" + points(p.human) +
             "\" fill=\"none\" stroke=\"#e15759\" stroke-width=\"2\" stroke-dasharray=\"6 3\"/>\n";
      const auto& e = p.human.back();
      svg += "<circle cx=\"" + X(e.x) + "\" cy=\"" + Y(e.y) + "\" r=\"4\" fill=\"#e15759\"/>\n";
    }
    svg += "<polyline points=\"" + points(p.robot) + "\" fill=\"none\" stroke=\"#4e79a7\" stroke-width=\"2\"/>\n";
    // Where the human was in view, the robot's path is drawn over in red.
    for (size_t i = 1; i < p.robot.size() && i < p.human_in_view.size(); ++i) {
      if (!p.human_in_view[i]) continue;
      svg += "<line x1=\"" + X(p.robot[i - 1].x) + "\" y1=\"" + Y(p.robot[i - 1].y) + "\" x2=\"" + X(p.robot[i].x) +
             "\" y2=\"" + Y(p.robot[i].y) + "\" stroke=\"#e15759\" stroke-width=\"3\" stroke-opacity=\"0.7\"/>\n";
    }
    svg += "<circle cx=\"" + X(p.start.x) + "\" cy=\"" + Y(p.start.y) + "\" r=\"4\" fill=\"black\"/>\n";
    // The goal: a five-pointed star.
    std::string star;
    for (int k = 0; k < 10; ++k) {
      const double a = M_PI / 2 + k * M_PI / 5, r = (k % 2 ? 0.07 : 0.17);
      star += X(p.goal.x + r * std::cos(a)) + "," + Y(p.goal.y + r * std::sin(a)) + " ";
    }
    svg += "<polygon points=\"" + star + "\" fill=\"#4e79a7\" stroke=\"#1f3b5a\"/>\n";
    if (!p.label.empty()) {
      svg += "<text x=\"" + X(p.start.x + 0.1) + "\" y=\"" + Y(p.start.y + 0.1) + "\" font-size=\"10\">" +
             xml_escape(p.label) + "</text>\n";
    }
  }
  // A 1 m scale bar.
  svg += "<line x1=\"" + fmt(width - 20 - scale) + "\" y1=\"" + fmt(height - 12) + "\" x2=\"" + fmt(width - 20) +
         "\" y2=\"" + fmt(height - 12) + "\" stroke=\"black\" stroke-width=\"2\"/>\n";
  svg += "<text x=\"" + fmt(width - 20 - scale / 2) + "\" y=\"" + fmt(height - 16) +
         "\" font-size=\"10\" text-anchor=\"middle\">1 m</text>\n";
  svg += "</svg>\n";
  return svg;
}

}  // namespace runner
