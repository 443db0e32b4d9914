// Scatter plots written as PNG: several series of points on log or linear axes, each with
// its own colour and marker, optionally joined by a line (a Pareto front, say), with a
// legend, tick labels and a title in a built-in bitmap font. Rasterized in software.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "plot/pareto_front.h"

namespace sph::plot {

struct Series {
  std::string label;  // legend text; a series with an empty label stays out of the legend
  std::array<std::uint8_t, 3> colour{0, 0, 0};
  // Points with a non-finite coordinate, or a non-positive one on a log axis, are skipped
  // (and counted under the plot; see hidden_points).
  std::vector<double> x, y;
  bool line = false;     // join the shown points in the order given (e.g. a Pareto front)
  bool markers = true;   // false: the line alone
  enum class Marker { Circle, Square, Triangle, Cross } marker = Marker::Circle;
};

struct ScatterPlot {
  std::string title, x_label, y_label;  // the y label is written horizontally above the axis
  bool log_x = true, log_y = true;
  std::vector<Series> series;
};

inline constexpr int kMinWidth = 200;
inline constexpr int kMinHeight = 150;

// RGBA pixels (alpha 255), top row first. Throws std::invalid_argument for a size under
// kMinWidth x kMinHeight, a series whose x and y differ in length, or a log axis with no
// point to show.
std::vector<std::uint8_t> render(const ScatterPlot& plot, int width, int height);
void write_png(const std::string& path, const ScatterPlot& plot, int width = 960, int height = 640);
// The pixel (column, row from the top) that the point (x, y) lands on in a plot rendered
// at that size, for tests and for callers that annotate. Throws std::invalid_argument for
// a coordinate the axis cannot show (not finite, or not positive on a log axis).
std::pair<int, int> to_pixel(const ScatterPlot& plot, int width, int height, double x, double y);
// How many points the plot leaves out (non-finite, or non-positive on a log axis).
std::size_t hidden_points(const ScatterPlot& plot);

}  // namespace sph::plot
