// An SVG plot of the prefix function f(t) with the deviation point marked
// (the paper's Fig. 7b), readable without any other tool.
#pragma once

#include <string>
#include <vector>

#include "metrics/frechet.h"

namespace metrics {

struct PrefixPlot {
  std::string title = "Deviation-aware Fréchet";
  std::vector<PrefixSample> continuous;  // drawn as a line; may be empty
  std::vector<PrefixSample> discrete;    // drawn as a step line; may be empty
  double t_star = 0.0;
  double f_star_m = 0.0;
  std::string t_star_label;  // e.g. "continuous, forward"; appended to the marker's text
  int width_px = 800;
  int height_px = 600;
};

// The complete SVG document: axes with ticks and labels (t in % of A's
// length, f in metres), the curves, a marker and a label at (t*, f(t*)), a
// title and a legend. Text is XML-escaped. std::invalid_argument if both
// curves are empty or a value is not finite.
std::string prefix_plot_svg(const PrefixPlot& plot);

}  // namespace metrics
