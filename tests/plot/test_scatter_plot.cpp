// Scatter plots (apps/plot/scatter_plot): points land where to_pixel says, decades where
// the ticks are, joined series along their segments, the legend where it hides the fewest
// points; the PNG reads back as rendered; bad input throws.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <unistd.h>

#include "plot/layout.h"
#include "plot/scatter_plot.h"
#include "render/png_io.h"

namespace sph::plot {
namespace {

using Rgb = std::array<std::uint8_t, 3>;
constexpr Rgb kWhite{255, 255, 255};
constexpr Rgb kBlue{31, 119, 180};
constexpr Rgb kRed{214, 39, 40};
constexpr Rgb kGreen{44, 160, 44};
constexpr Rgb kPurple{148, 103, 189};

constexpr int kWidth = 480, kHeight = 320;

Rgb at(const std::vector<std::uint8_t>& rgba, int width, int x, int y) {
  const std::size_t k = 4 * (static_cast<std::size_t>(y) * width + x);
  return {rgba[k], rgba[k + 1], rgba[k + 2]};
}

Series series(std::string label, Rgb colour, std::vector<double> x, std::vector<double> y) {
  Series s;
  s.label = std::move(label);
  s.colour = colour;
  s.x = std::move(x);
  s.y = std::move(y);
  return s;
}

// Costs from 3e-3 to 450 and errors from 2e-4 to 0.5: axes 1e-3..1e3 by 1e-4..1e0.
ScatterPlot decades_plot() {
  ScatterPlot plot;
  plot.title = "decades";
  plot.x_label = "cost";
  plot.y_label = "error";
  plot.series.push_back(series("runs", kBlue, {3e-3, 0.2, 7, 450}, {0.5, 2e-2, 3e-3, 2e-4}));
  return plot;
}

TEST(ScatterPlot, DecadesLandOnTheirTicks) {
  const ScatterPlot plot = decades_plot();
  const Layout layout = make_layout(plot, kWidth, kHeight);
  ASSERT_EQ(layout.x_axis.low, 1e-3);
  ASSERT_EQ(layout.x_axis.high, 1e3);
  ASSERT_EQ(layout.y_axis.low, 1e-4);
  ASSERT_EQ(layout.y_axis.high, 1);
  std::vector<int> x_majors, y_majors;
  for (const PlacedTick& t : layout.x_ticks)
    if (t.major) x_majors.push_back(t.pixel);
  for (const PlacedTick& t : layout.y_ticks)
    if (t.major) y_majors.push_back(t.pixel);
  ASSERT_EQ(x_majors.size(), 7u);
  ASSERT_EQ(y_majors.size(), 5u);
  for (int e = -3; e <= 3; ++e)
    EXPECT_EQ(to_pixel(plot, kWidth, kHeight, std::pow(10.0, e), 1e-2).first, x_majors[e + 3]) << e;
  for (int e = -4; e <= 0; ++e)
    EXPECT_EQ(to_pixel(plot, kWidth, kHeight, 1, std::pow(10.0, e)).second, y_majors[e + 4]) << e;
  // The ends of the range are the frame; decades are evenly spaced (to rounding).
  EXPECT_EQ(to_pixel(plot, kWidth, kHeight, 1e-3, 1e-4), std::make_pair(layout.frame.left, layout.frame.bottom));
  EXPECT_EQ(to_pixel(plot, kWidth, kHeight, 1e3, 1), std::make_pair(layout.frame.right, layout.frame.top));
  for (std::size_t k = 2; k < x_majors.size(); ++k)
    EXPECT_NEAR(x_majors[k] - x_majors[k - 1], x_majors[1] - x_majors[0], 1);

  // And the rendered image has a tick mark at each of those pixels, just inside the frame.
  const auto rgba = render(plot, kWidth, kHeight);
  for (int px : x_majors) EXPECT_LT(at(rgba, kWidth, px, layout.frame.bottom - 2)[0], 100) << px;
  for (int py : y_majors) EXPECT_LT(at(rgba, kWidth, layout.frame.left + 2, py)[0], 100) << py;
  EXPECT_EQ(layout.x_tick_labels.front().text, "1e-3");
  EXPECT_EQ(layout.y_tick_labels.back().text, "1e0");
}

TEST(ScatterPlot, ToPixelIsMonotone) {
  const ScatterPlot plot = decades_plot();
  std::pair<int, int> previous = to_pixel(plot, kWidth, kHeight, 1e-3, 1e-4);
  for (int k = 1; k <= 600; ++k) {
    const double x = std::pow(10.0, -3 + k * 0.01), y = std::pow(10.0, -4 + k * 0.01 * 4 / 6);
    const auto p = to_pixel(plot, kWidth, kHeight, x, y);
    EXPECT_GE(p.first, previous.first) << x;
    EXPECT_LE(p.second, previous.second) << y;  // rows count down the image
    previous = p;
  }
  EXPECT_GT(previous.first - to_pixel(plot, kWidth, kHeight, 1e-3, 1).first, 300);
}

TEST(ScatterPlot, LinearAxesPutTheirTicksOnRoundValues) {
  ScatterPlot plot;
  plot.log_x = plot.log_y = false;
  plot.series.push_back(series("s", kBlue, {-1.7, 3.2, 8.9}, {0.1, 0.45, 0.2}));
  const Layout layout = make_layout(plot, kWidth, kHeight);
  for (const Tick& t : layout.x_axis.ticks) {
    const int px = to_pixel(plot, kWidth, kHeight, t.value, 0.2).first;
    bool on_tick = false;
    for (const PlacedTick& placed : layout.x_ticks) on_tick |= placed.pixel == px;
    EXPECT_TRUE(on_tick) << t.value;
  }
  EXPECT_LE(layout.x_axis.low, -1.7);
  EXPECT_GE(layout.x_axis.high, 8.9);
  EXPECT_LT(to_pixel(plot, kWidth, kHeight, -1, 0.2).first, to_pixel(plot, kWidth, kHeight, 0, 0.2).first);
  EXPECT_NO_THROW(to_pixel(plot, kWidth, kHeight, -1, -5));  // negative values are fine on linear axes
}

// Every pixel of exactly `colour` is within `reach` of one of `points` or in the legend.
void expect_only_near(const std::vector<std::uint8_t>& rgba, const Layout& layout, Rgb colour,
                      const std::vector<std::pair<int, int>>& points, int reach) {
  int strays = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (at(rgba, kWidth, x, y) != colour || layout.legend.contains(x, y)) continue;
      bool near = false;
      for (const auto& [px, py] : points) near |= std::abs(x - px) <= reach && std::abs(y - py) <= reach;
      strays += !near;
    }
  EXPECT_EQ(strays, 0);
}

TEST(ScatterPlot, EachPointIsDrawnInItsColourAndNothingElseIs) {
  ScatterPlot plot = decades_plot();
  plot.series.push_back(series("other", kRed, {1e-2, 30}, {1e-3, 0.1}));
  plot.series.back().marker = Series::Marker::Square;
  const Layout layout = make_layout(plot, kWidth, kHeight);
  const auto rgba = render(plot, kWidth, kHeight);
  for (const Series& s : plot.series) {
    std::vector<std::pair<int, int>> points;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      points.push_back(to_pixel(plot, kWidth, kHeight, s.x[i], s.y[i]));
      EXPECT_EQ(at(rgba, kWidth, points.back().first, points.back().second), s.colour) << s.label << " " << i;
    }
    expect_only_near(rgba, layout, s.colour, points, 5);
  }
  // A blank stretch of the frame, between points, is background or grid: light grey at most.
  const auto a = to_pixel(plot, kWidth, kHeight, 1e-2, 1e-3), b = to_pixel(plot, kWidth, kHeight, 7, 3e-3);
  for (int x = a.first + 8; x < b.first - 8; ++x) {
    const Rgb c = at(rgba, kWidth, x, a.second);
    EXPECT_TRUE(c[0] == c[1] && c[1] == c[2] && c[0] >= 220) << x;
  }
}

TEST(ScatterPlot, AJoinedSeriesHasItsColourAlongEachSegment) {
  ScatterPlot plot;
  Series front = series("front", kGreen, {2, 40, 900}, {0.5, 0.03, 0.002});
  front.line = true;
  front.markers = false;
  plot.series.push_back(front);
  const auto rgba = render(plot, kWidth, kHeight);
  for (std::size_t i = 1; i < front.x.size(); ++i) {
    const auto p = to_pixel(plot, kWidth, kHeight, front.x[i - 1], front.y[i - 1]);
    const auto q = to_pixel(plot, kWidth, kHeight, front.x[i], front.y[i]);
    for (double t : {0.25, 0.5, 0.75}) {
      const int x = static_cast<int>(std::lround(p.first + t * (q.first - p.first)));
      const int y = static_cast<int>(std::lround(p.second + t * (q.second - p.second)));
      // The 2-pixel line covers at least one pixel of the 3 x 3 around any point of it fully.
      bool found = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) found |= at(rgba, kWidth, x + dx, y + dy) == kGreen;
      EXPECT_TRUE(found) << "segment " << i << " at " << t;
    }
  }
  // Unjoined, the same points leave the midpoints blank.
  plot.series[0].line = false;
  plot.series[0].markers = true;
  const auto dots = render(plot, kWidth, kHeight);
  const auto p = to_pixel(plot, kWidth, kHeight, 2, 0.5), q = to_pixel(plot, kWidth, kHeight, 40, 0.03);
  EXPECT_NE(at(dots, kWidth, (p.first + q.first) / 2, (p.second + q.second) / 2), kGreen);
}

TEST(ScatterPlot, MarkerShapesDiffer) {
  const Series::Marker markers[] = {Series::Marker::Circle, Series::Marker::Square, Series::Marker::Triangle,
                                    Series::Marker::Cross};
  std::vector<std::vector<bool>> shapes;
  for (Series::Marker m : markers) {
    ScatterPlot plot;
    plot.series.push_back(series("", kPurple, {1, 100}, {1, 100}));
    plot.series[0].marker = m;
    const auto rgba = render(plot, kWidth, kHeight);
    const auto [cx, cy] = to_pixel(plot, kWidth, kHeight, 10 * std::sqrt(10.0), 10);  // blank: off the points
    EXPECT_NE(at(rgba, kWidth, cx, cy), kPurple);
    const auto [px, py] = to_pixel(plot, kWidth, kHeight, 1, 1);
    std::vector<bool> shape;
    int size = 0;
    for (int dy = -6; dy <= 6; ++dy)
      for (int dx = -6; dx <= 6; ++dx) {
        shape.push_back(at(rgba, kWidth, px + dx, py + dy) == kPurple);
        size += shape.back();
      }
    EXPECT_GE(size, 9);    // about 7 pixels across...
    EXPECT_LE(size, 81);   // ... and no more than 9
    for (const auto& other : shapes) EXPECT_NE(shape, other);
    shapes.push_back(shape);
  }
}

TEST(ScatterPlot, TheLegendTakesTheCornerWithTheFewestPoints) {
  // Points crowd the top right and the bottom left; the top left is empty.
  ScatterPlot plot;
  plot.series.push_back(series("crowd", kBlue, {800, 900, 700, 1.1, 1.3, 1.2}, {0.9, 0.8, 0.7, 1e-3, 1.2e-3, 1.1e-3}));
  plot.series.push_back(series("", kRed, {600, 1.5}, {0.5, 1.5e-3}));  // unlabelled: not in the legend
  plot.series.push_back(series("few", kGreen, {30}, {1e-2}));
  const Layout layout = make_layout(plot, kWidth, kHeight);
  ASSERT_FALSE(layout.legend.empty());
  EXPECT_EQ(layout.legend_series, (std::vector<std::size_t>{0, 2}));
  const int mid_x = (layout.frame.left + layout.frame.right) / 2, mid_y = (layout.frame.top + layout.frame.bottom) / 2;
  EXPECT_LT(layout.legend.right, mid_x);
  EXPECT_LT(layout.legend.bottom, mid_y);
  // The legend shows each labelled series' marker.
  const auto rgba = render(plot, kWidth, kHeight);
  int blue = 0, green = 0, red = 0;
  for (int y = layout.legend.top; y <= layout.legend.bottom; ++y)
    for (int x = layout.legend.left; x <= layout.legend.right; ++x) {
      blue += at(rgba, kWidth, x, y) == kBlue;
      green += at(rgba, kWidth, x, y) == kGreen;
      red += at(rgba, kWidth, x, y) == kRed;
    }
  EXPECT_GT(blue, 0);
  EXPECT_GT(green, 0);
  EXPECT_EQ(red, 0);
  // Without labels, no legend.
  for (Series& s : plot.series) s.label.clear();
  EXPECT_TRUE(make_layout(plot, kWidth, kHeight).legend.empty());
}

TEST(ScatterPlot, PointsTheLogAxesCannotShowAreSkippedAndCounted) {
  ScatterPlot plot = decades_plot();
  plot.series.push_back(series("bad", kRed, {0, -1, 5, NAN, 2}, {1, 1, 0, 1, INFINITY}));
  EXPECT_EQ(hidden_points(plot), 5u);
  const Layout layout = make_layout(plot, kWidth, kHeight);
  EXPECT_EQ(layout.hidden_points, 5u);
  EXPECT_EQ(layout.note.text.rfind("5 points not shown", 0), 0u) << layout.note.text;
  EXPECT_EQ(layout.x_axis.low, 1e-3);  // the range comes from the points shown
  EXPECT_NO_THROW(render(plot, kWidth, kHeight));
  EXPECT_THROW(to_pixel(plot, kWidth, kHeight, 0, 1), std::invalid_argument);
  EXPECT_THROW(to_pixel(plot, kWidth, kHeight, 1, NAN), std::invalid_argument);
  EXPECT_TRUE(make_layout(decades_plot(), kWidth, kHeight).note.text.empty());
  // On linear axes only non-finite values are left out.
  plot.log_x = plot.log_y = false;
  EXPECT_EQ(hidden_points(plot), 2u);
}

TEST(ScatterPlot, BadInputThrows) {
  const ScatterPlot good = decades_plot();
  EXPECT_THROW(render(good, kMinWidth - 1, kHeight), std::invalid_argument);
  EXPECT_THROW(render(good, kWidth, kMinHeight - 1), std::invalid_argument);
  EXPECT_THROW(render(good, 0, 0), std::invalid_argument);
  EXPECT_NO_THROW(render(good, kMinWidth, kMinHeight));

  ScatterPlot mismatched = good;
  mismatched.series[0].y.pop_back();
  EXPECT_THROW(render(mismatched, kWidth, kHeight), std::invalid_argument);
  EXPECT_THROW(to_pixel(mismatched, kWidth, kHeight, 1, 1), std::invalid_argument);

  ScatterPlot no_positive_x;
  no_positive_x.series.push_back(series("s", kBlue, {0, -1}, {1, 2}));
  EXPECT_THROW(render(no_positive_x, kWidth, kHeight), std::invalid_argument);
  no_positive_x.log_x = false;
  EXPECT_NO_THROW(render(no_positive_x, kWidth, kHeight));
  ScatterPlot no_positive_y;
  no_positive_y.series.push_back(series("s", kBlue, {1, 2}, {0, -3}));
  EXPECT_THROW(render(no_positive_y, kWidth, kHeight), std::invalid_argument);
  // Positive x and positive y, but never in the same point.
  ScatterPlot crossed;
  crossed.series.push_back(series("s", kBlue, {1, -1}, {-1, 1}));
  EXPECT_THROW(render(crossed, kWidth, kHeight), std::invalid_argument);
  ScatterPlot empty;
  EXPECT_THROW(render(empty, kWidth, kHeight), std::invalid_argument);
  empty.log_x = empty.log_y = false;
  EXPECT_NO_THROW(render(empty, kWidth, kHeight));  // linear axes: an empty frame

  EXPECT_THROW(write_png("/nonexistent-folder/plot.png", good), std::runtime_error);
}

TEST(ScatterPlot, RenderingIsDeterministicAndShowsTheTitle) {
  const ScatterPlot plot = decades_plot();
  const auto a = render(plot, kWidth, kHeight);
  EXPECT_EQ(a, render(plot, kWidth, kHeight));
  ASSERT_EQ(a.size(), 4u * kWidth * kHeight);
  const Layout layout = make_layout(plot, kWidth, kHeight);
  int ink = 0;
  for (int y = layout.title.y; y < layout.title.y + 16; ++y)
    for (int x = 0; x < kWidth; ++x) ink += at(a, kWidth, x, y)[0] < 100;
  EXPECT_GT(ink, 20);
  EXPECT_EQ(layout.title.scale, 2);
}

TEST(ScatterPlot, ThePngReadsBackAsRendered) {
  const ScatterPlot plot = decades_plot();
  const auto path = std::filesystem::temp_directory_path() / ("sph_plot_test_" + std::to_string(::getpid()) + ".png");
  write_png(path.string(), plot, kWidth, kHeight);
  int w = 0, h = 0;
  EXPECT_EQ(render::read_png(path.string(), &w, &h), render(plot, kWidth, kHeight));
  EXPECT_EQ(w, kWidth);
  EXPECT_EQ(h, kHeight);
  std::filesystem::remove(path);
}

// A trade study as `sph study` will draw it: three studies, each with its Pareto front.
// The PNG stays in the temp folder (overwritten each run) for a look by eye.
TEST(ScatterPlot, WritesAnExampleStudyPlot) {
  ScatterPlot plot;
  plot.title = "Speed / accuracy trade study";
  plot.x_label = "cost (ms per simulated second)";
  plot.y_label = "error";
  const Rgb colours[] = {kBlue, kRed, kGreen};
  const Series::Marker markers[] = {Series::Marker::Circle, Series::Marker::Square, Series::Marker::Triangle};
  const char* names[] = {"dam break", "cantilever", "crack"};
  std::srand(3);
  for (int k = 0; k < 3; ++k) {
    Series runs = series(names[k], colours[k], {}, {});
    runs.marker = markers[k];
    for (int i = 0; i < 12; ++i) {
      const double cost = std::pow(10.0, 0.5 + 3.5 * std::rand() / RAND_MAX);
      runs.x.push_back(cost);
      runs.y.push_back(3 * std::pow(cost, -0.6 - 0.2 * k) * (1 + 3.0 * std::rand() / RAND_MAX));
    }
    Series front = series("", colours[k], {}, {});
    front.line = true;
    front.markers = false;
    for (std::size_t i : pareto_front(runs.x, runs.y)) {
      front.x.push_back(runs.x[i]);
      front.y.push_back(runs.y[i]);
    }
    plot.series.push_back(runs);
    plot.series.push_back(front);
  }
  const auto folder = std::filesystem::temp_directory_path() / "sph_plot_example";
  std::filesystem::create_directories(folder);
  const auto path = folder / "plot-example.png";
  write_png(path.string(), plot);
  int w = 0, h = 0;
  EXPECT_EQ(render::read_png(path.string(), &w, &h).size(), 4u * 960 * 640);
  std::cout << "example plot: " << path.string() << "\n";
}

}  // namespace
}  // namespace sph::plot
