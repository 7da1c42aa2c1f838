#include "metrics/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace metrics {

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// 1, 2, 2.5 or 5 times a power of ten, at least raw.
double nice_step(double raw) {
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * p >= raw * (1 - 1e-12)) return m * p;
  }
  return 10.0 * p;
}

int decimals_for(double step) {
  int d = 0;
  while (d < 9 && std::abs(step * std::pow(10.0, d) - std::round(step * std::pow(10.0, d))) > 1e-9) ++d;
  return d;
}

}  // namespace

std::string prefix_plot_svg(const PrefixPlot& p) {
  if (p.continuous.empty() && p.discrete.empty()) {
    throw std::invalid_argument("metrics: prefix_plot_svg: nothing to plot");
  }
  if (p.width_px < 200 || p.height_px < 150) {
    throw std::invalid_argument("metrics: prefix_plot_svg: plot smaller than 200 x 150 px");
  }
  double fmax = p.f_star_m;
  for (const auto* series : {&p.continuous, &p.discrete}) {
    for (const PrefixSample& s : *series) {
      if (!std::isfinite(s.t) || !std::isfinite(s.f_m)) {
        throw std::invalid_argument("metrics: prefix_plot_svg: non-finite sample");
      }
      fmax = std::max(fmax, s.f_m);
    }
  }
  if (!std::isfinite(p.t_star) || !std::isfinite(p.f_star_m)) {
    throw std::invalid_argument("metrics: prefix_plot_svg: non-finite t* or f(t*)");
  }
  if (!(fmax > 0.0)) fmax = 1.0;
  const double ystep = nice_step(fmax / 5.0);
  const double ymax = ystep * std::ceil(fmax * 1.0000001 / ystep);
  const int ydec = decimals_for(ystep);

  const double W = p.width_px, H = p.height_px;
  const double left = 90, right = 30, top = 60, bottom = 75;
  const double pw = W - left - right, ph = H - top - bottom;
  const auto X = [&](double t) { return left + std::clamp(t, 0.0, 1.0) * pw; };
  const auto Y = [&](double f) { return top + ph - std::clamp(f / ymax, 0.0, 1.0) * ph; };

  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(p.width_px) +
       "\" height=\"" + std::to_string(p.height_px) + "\" viewBox=\"0 0 " +
       std::to_string(p.width_px) + " " + std::to_string(p.height_px) +
       "\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n";
  s += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s += "<text x=\"" + fmt("%.1f", W / 2) + "\" y=\"32\" text-anchor=\"middle\" font-size=\"20\">" +
       escape(p.title) + "</text>\n";
  // Grid, ticks and tick labels.
  s += "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  for (int k = 0; k <= 10; ++k) {
    const double x = X(k / 10.0);
    s += "<line x1=\"" + fmt("%.2f", x) + "\" y1=\"" + fmt("%.2f", top) + "\" x2=\"" +
         fmt("%.2f", x) + "\" y2=\"" + fmt("%.2f", top + ph) + "\"/>\n";
  }
  const int ny = static_cast<int>(std::lround(ymax / ystep));
  for (int k = 0; k <= ny; ++k) {
    const double y = Y(k * ystep);
    s += "<line x1=\"" + fmt("%.2f", left) + "\" y1=\"" + fmt("%.2f", y) + "\" x2=\"" +
         fmt("%.2f", left + pw) + "\" y2=\"" + fmt("%.2f", y) + "\"/>\n";
  }
  s += "</g>\n<g font-size=\"13\" fill=\"black\">\n";
  for (int k = 0; k <= 10; ++k) {
    const double x = X(k / 10.0);
    s += "<line x1=\"" + fmt("%.2f", x) + "\" y1=\"" + fmt("%.2f", top + ph) + "\" x2=\"" +
         fmt("%.2f", x) + "\" y2=\"" + fmt("%.2f", top + ph + 6) + "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + fmt("%.2f", x) + "\" y=\"" + fmt("%.2f", top + ph + 22) +
         "\" text-anchor=\"middle\">" + std::to_string(k * 10) + "</text>\n";
  }
  for (int k = 0; k <= ny; ++k) {
    const double y = Y(k * ystep);
    char label[64];
    std::snprintf(label, sizeof label, "%.*f", ydec, k * ystep);
    s += "<line x1=\"" + fmt("%.2f", left - 6) + "\" y1=\"" + fmt("%.2f", y) + "\" x2=\"" +
         fmt("%.2f", left) + "\" y2=\"" + fmt("%.2f", y) + "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + fmt("%.2f", left - 10) + "\" y=\"" + fmt("%.2f", y + 4.5) +
         "\" text-anchor=\"end\">" + label + "</text>\n";
  }
  s += "</g>\n";
  // Axes and their labels.
  s += "<rect x=\"" + fmt("%.2f", left) + "\" y=\"" + fmt("%.2f", top) + "\" width=\"" +
       fmt("%.2f", pw) + "\" height=\"" + fmt("%.2f", ph) +
       "\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\"/>\n";
  s += "<text x=\"" + fmt("%.2f", left + pw / 2) + "\" y=\"" + fmt("%.2f", H - 22) +
       "\" text-anchor=\"middle\" font-size=\"15\">t: share of the robot trajectory A [%]</text>\n";
  s += "<text transform=\"translate(26 " + fmt("%.2f", top + ph / 2) +
       ") rotate(-90)\" text-anchor=\"middle\" font-size=\"15\">f(A, B, t) [m]</text>\n";
  // Curves.
  if (!p.discrete.empty()) {
    std::string pts;
    for (std::size_t i = 0; i < p.discrete.size(); ++i) {
      if (i > 0) pts += fmt("%.2f", X(p.discrete[i].t)) + "," + fmt("%.2f", Y(p.discrete[i - 1].f_m)) + " ";
      pts += fmt("%.2f", X(p.discrete[i].t)) + "," + fmt("%.2f", Y(p.discrete[i].f_m)) + " ";
    }
    s += "<polyline points=\"" + pts +
         "\" fill=\"none\" stroke=\"#e07b00\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"/>\n";
  }
  if (!p.continuous.empty()) {
    std::string pts;
    for (const PrefixSample& q : p.continuous) pts += fmt("%.2f", X(q.t)) + "," + fmt("%.2f", Y(q.f_m)) + " ";
    s += "<polyline points=\"" + pts + "\" fill=\"none\" stroke=\"#1f5fbf\" stroke-width=\"2.2\"/>\n";
  }
  // The deviation point.
  const double mx = X(p.t_star), my = Y(p.f_star_m);
  s += "<line x1=\"" + fmt("%.2f", mx) + "\" y1=\"" + fmt("%.2f", top) + "\" x2=\"" + fmt("%.2f", mx) +
       "\" y2=\"" + fmt("%.2f", top + ph) + "\" stroke=\"#c00000\" stroke-width=\"1.2\" stroke-dasharray=\"4 4\"/>\n";
  s += "<circle cx=\"" + fmt("%.2f", mx) + "\" cy=\"" + fmt("%.2f", my) +
       "\" r=\"6\" fill=\"#c00000\" stroke=\"white\" stroke-width=\"1.5\"/>\n";
  std::string label = "t* = " + fmt("%.1f", 100.0 * p.t_star) + " %, f(t*) = " +
                      fmt("%.3f", p.f_star_m) + " m";
  if (!p.t_star_label.empty()) label += " (" + p.t_star_label + ")";
  const bool to_left = p.t_star > 0.5;
  const double ly = std::clamp(my - 14.0, top + 16.0, top + ph - 8.0);
  s += "<text x=\"" + fmt("%.2f", to_left ? mx - 10 : mx + 10) + "\" y=\"" + fmt("%.2f", ly) +
       "\" text-anchor=\"" + (to_left ? "end" : "start") +
       "\" font-size=\"14\" fill=\"#c00000\" stroke=\"white\" stroke-width=\"4\" paint-order=\"stroke\">" +
       escape(label) + "</text>\n";
  // Legend, upper left (f is non-decreasing, so that corner is usually free).
  double ly2 = top + 22;
  s += "<g font-size=\"13\">\n";
  if (!p.continuous.empty()) {
    s += "<line x1=\"" + fmt("%.2f", left + 14) + "\" y1=\"" + fmt("%.2f", ly2 - 4) + "\" x2=\"" +
         fmt("%.2f", left + 44) + "\" y2=\"" + fmt("%.2f", ly2 - 4) +
         "\" stroke=\"#1f5fbf\" stroke-width=\"2.2\"/>\n<text x=\"" + fmt("%.2f", left + 52) +
         "\" y=\"" + fmt("%.2f", ly2) + "\">continuous f(t)</text>\n";
    ly2 += 20;
  }
  if (!p.discrete.empty()) {
    s += "<line x1=\"" + fmt("%.2f", left + 14) + "\" y1=\"" + fmt("%.2f", ly2 - 4) + "\" x2=\"" +
         fmt("%.2f", left + 44) + "\" y2=\"" + fmt("%.2f", ly2 - 4) +
         "\" stroke=\"#e07b00\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"/>\n<text x=\"" +
         fmt("%.2f", left + 52) + "\" y=\"" + fmt("%.2f", ly2) + "\">discrete f(t)</text>\n";
    ly2 += 20;
  }
  s += "<circle cx=\"" + fmt("%.2f", left + 29) + "\" cy=\"" + fmt("%.2f", ly2 - 4) +
       "\" r=\"5\" fill=\"#c00000\"/>\n<text x=\"" + fmt("%.2f", left + 52) + "\" y=\"" +
       fmt("%.2f", ly2) + "\">deviation point t*</text>\n</g>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace metrics
