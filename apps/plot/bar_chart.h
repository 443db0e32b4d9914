// Stacked horizontal bar charts written as PNG: one bar a row, each the sum of its segments
// (a step's phases, say) laid end to end from zero along a linear axis, with its label on
// the left, a note on the right, an optional marker across it (a median, say) and a legend
// of the segments above. The look and font of the scatter plots (scatter_plot.h).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "plot/canvas.h"

namespace sph::plot {

struct StackedBar {
  std::string label;           // left of the bar
  std::vector<double> values;  // one per segment of the chart, finite and >= 0
  std::string note;            // right of the bar
  double marker = std::numeric_limits<double>::quiet_NaN();  // a line across the bar where finite (>= 0)
  bool gap_before = false;     // half a row of space above the bar (between groups)
};

struct StackedBarChart {
  std::string title, x_label;
  std::vector<std::string> segments;  // the legend's labels, in stacking order from zero
  std::vector<Colour> colours;        // one per segment
  std::string marker_label;           // the legend's entry for the markers ("": none)
  std::vector<StackedBar> bars;       // top down
};

// A segment's pixels: columns [left, right), rows [top, bottom].
struct PixelSpan {
  int left = 0, right = 0, top = 0, bottom = 0;
};

// The image height at which each bar has its row (render() draws at that height).
int bar_chart_height(const StackedBarChart& chart, int width);
// RGBA pixels (alpha 255), top row first, bar_chart_height rows. Throws
// std::invalid_argument for a width under kBarChartMinWidth, no bars, a colour missing for
// a segment, a bar whose values do not match the segments, a value (or marker) that is
// negative or not finite, or labels and notes too wide to leave the bars room.
std::vector<std::uint8_t> render(const StackedBarChart& chart, int width);
void write_png(const std::string& path, const StackedBarChart& chart, int width = 960);
// Where segment `segment` of bar `bar` is drawn, and the column a value lands on along the
// axis, at that width (for tests and callers that annotate); the same checks as render().
PixelSpan segment_pixels(const StackedBarChart& chart, int width, std::size_t bar, std::size_t segment);
int value_column(const StackedBarChart& chart, int width, double value);

inline constexpr int kBarChartMinWidth = 320;

}  // namespace sph::plot
