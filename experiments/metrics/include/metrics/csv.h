// Reading planar trajectories from CSV for the metrics tools.
#pragma once

#include <string>
#include <string_view>

#include "metrics/frechet.h"

namespace metrics {

// One point per line: comma-separated numbers; the x and y columns are the
// first two, or the columns named "x" and "y" if the first line is a header
// (a first line that is not all numbers is taken as one). Blank lines and
// lines starting with '#' are skipped; spaces around fields are ignored.
// Any other bad line throws std::runtime_error "<name>:<line>: <what>"; a
// file without points throws too.
Curve parse_curve_csv(std::string_view text, const std::string& name);
// Reads the file and parses it; the error names the path.
Curve read_curve_csv(const std::string& path);

}  // namespace metrics
