// Where each part of a scatter plot goes at a given image size: the frame, the axes and
// their ticks, the text, and the legend's corner. Pure geometry, shared by render() and
// to_pixel() so a point lands on the same pixel in both.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "plot/axis.h"
#include "plot/scatter_plot.h"

namespace sph::plot {

// Whether an axis can show the coordinate v: finite, and positive on a log axis.
inline bool shown_on(bool log, double v) { return std::isfinite(v) && (!log || v > 0); }

struct Rect {
  int left = 0, top = 0, right = -1, bottom = -1;  // inclusive; right < left: empty
  bool empty() const { return right < left || bottom < top; }
  bool contains(int x, int y) const { return x >= left && x <= right && y >= top && y <= bottom; }
};

// A line of text at its top-left pixel.
struct Text {
  int x = 0, y = 0;
  int scale = 1;
  std::string text;
};

struct PlacedTick {
  int pixel;  // column on the x axis, row on the y axis
  bool major;
};

struct Layout {
  // The frame's pixels: the low ends of the axes map onto its left and bottom edges, the
  // high ends onto its right and top edges.
  Rect frame;
  Axis x_axis, y_axis;
  // The ticks drawn: minor ones only where decades are wide enough to tell them apart.
  std::vector<PlacedTick> x_ticks, y_ticks;
  // Tick labels, thinned to every k-th tick where they would otherwise overlap.
  std::vector<Text> x_tick_labels, y_tick_labels;
  Text title, x_label, y_label, note;  // note: how many points are not shown, if any
  // The legend box, in the frame corner that covers the fewest points; empty when no
  // series has a label. One row per entry of legend_series, top down.
  Rect legend;
  std::vector<std::size_t> legend_series;
  std::size_t hidden_points = 0;

  // Whether the point can be shown on these axes (finite; positive on a log axis).
  bool shown(double x, double y) const;
  std::pair<int, int> pixel(double x, double y) const;
};

inline constexpr int kLegendRow = 12;    // pixels per legend entry
inline constexpr int kLegendSwatch = 14;  // width of the marker/line sample in the legend
inline constexpr int kLegendPadding = 6;

// Checks the plot (the errors render() documents) and lays it out.
Layout make_layout(const ScatterPlot& plot, int width, int height);

}  // namespace sph::plot
