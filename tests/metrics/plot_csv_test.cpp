#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "metrics/csv.h"
#include "metrics/frechet.h"
#include "metrics/plot.h"

using namespace metrics;

namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(Plot, HasAxesCurvesMarkerAndTitle) {
  const Curve a{{0, 0}, {2, 0}};
  const Curve b{{0, 0}, {1, 0}};
  PrefixPlot p;
  p.title = "A & B <test>";
  p.continuous = PrefixFrechet(a, b).sample();
  p.discrete = DiscretePrefixFrechet(a, b).sample();
  p.t_star = 0.5;
  p.f_star_m = 0.0;
  p.t_star_label = "continuous, forward";
  const std::string svg = prefix_plot_svg(p);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("A &amp; B &lt;test&gt;"), std::string::npos);
  EXPECT_NE(svg.find("t: share of the robot trajectory A [%]"), std::string::npos);
  EXPECT_NE(svg.find("f(A, B, t) [m]"), std::string::npos);
  EXPECT_NE(svg.find("t* = 50.0 %, f(t*) = 0.000 m (continuous, forward)"), std::string::npos);
  EXPECT_EQ(count(svg, "<polyline"), 2u);
  // x ticks 0..100 and y ticks up to f(1) = 1 m in steps of 0.2.
  EXPECT_NE(svg.find(">100</text>"), std::string::npos);
  EXPECT_NE(svg.find(">1.0</text>"), std::string::npos);
  EXPECT_NE(svg.find(">0.2</text>"), std::string::npos);
  // Same input, same bytes.
  EXPECT_EQ(svg, prefix_plot_svg(p));
}

TEST(Plot, RejectsBadInput) {
  PrefixPlot p;
  EXPECT_THROW(prefix_plot_svg(p), std::invalid_argument);
  p.continuous = {{0, 0}, {1, NAN}};
  EXPECT_THROW(prefix_plot_svg(p), std::invalid_argument);
  p.continuous = {{0, 0}, {1, 0}};  // all zero: still a readable plot
  EXPECT_NO_THROW(prefix_plot_svg(p));
}

TEST(Csv, HeaderCommentsAndColumns) {
  const Curve c = parse_curve_csv("# a comment\r\nt, yaw, y, x\r\n0, 1, 2, 3\r\n\r\n1,1,-4.5,5e-1\n", "c.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_DOUBLE_EQ(c[0].x, 3);
  EXPECT_DOUBLE_EQ(c[0].y, 2);
  EXPECT_DOUBLE_EQ(c[1].x, 0.5);
  EXPECT_DOUBLE_EQ(c[1].y, -4.5);
  const Curve d = parse_curve_csv("1,2\n3,4", "d.csv");  // no header, no final newline
  ASSERT_EQ(d.size(), 2u);
  EXPECT_DOUBLE_EQ(d[1].y, 4);
}

TEST(Csv, ErrorsNameFileAndLine) {
  const auto message = [](const std::string& text) {
    try {
      parse_curve_csv(text, "bad.csv");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("x,y\n1,2\n3\n"), "bad.csv:3: expected at least 2 fields, got 1");
  EXPECT_EQ(message("1,2\nnan,2\n"), "bad.csv:2: x is not a finite number: 'nan'");
  EXPECT_EQ(message("1,2\n1,2x\n"), "bad.csv:2: y is not a finite number: '2x'");
  EXPECT_EQ(message("x,q\n1,2\n"), "bad.csv:1: header names only one of x and y");
  EXPECT_EQ(message("# nothing\n"), "bad.csv: no points");
  EXPECT_THROW(read_curve_csv("/nonexistent/file.csv"), std::runtime_error);
}
