#include "plot/layout.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "plot/bitmap_font.h"

namespace sph::plot {
namespace {

constexpr int kMargin = 10;        // around the whole image
constexpr int kTickLabelGap = 5;   // between the frame and its tick labels
constexpr int kLineHeight = font::kGlyphHeight;
constexpr int kLegendInset = 8;    // between the legend box and the frame
constexpr int kMinorTicksFrom = 40;  // decade width in pixels below which 2..9 are dropped
constexpr int kMinFrame = 40;      // the smallest frame (either way) worth drawing

// The smallest and largest coordinate of the points shown, per axis.
struct DataRange {
  double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
  double y_min = x_min, y_max = -x_min;
  std::size_t shown = 0, hidden = 0;
};

DataRange data_range(const ScatterPlot& plot) {
  DataRange r;
  for (const Series& s : plot.series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!shown_on(plot.log_x, s.x[i]) || !shown_on(plot.log_y, s.y[i])) {
        ++r.hidden;
        continue;
      }
      ++r.shown;
      r.x_min = std::min(r.x_min, s.x[i]);
      r.x_max = std::max(r.x_max, s.x[i]);
      r.y_min = std::min(r.y_min, s.y[i]);
      r.y_max = std::max(r.y_max, s.y[i]);
    }
  return r;
}

bool any_positive(const ScatterPlot& plot, bool of_x) {
  for (const Series& s : plot.series)
    for (double v : of_x ? s.x : s.y)
      if (shown_on(true, v)) return true;
  return false;
}

void check_sizes(const ScatterPlot& plot, int width, int height) {
  if (width < kMinWidth || height < kMinHeight)
    throw std::invalid_argument("plot: " + std::to_string(width) + " x " + std::to_string(height) +
                                " pixels is too small (at least " + std::to_string(kMinWidth) + " x " +
                                std::to_string(kMinHeight) + ")");
  for (const Series& s : plot.series)
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("plot: series \"" + s.label + "\" has " + std::to_string(s.x.size()) +
                                  " x values but " + std::to_string(s.y.size()) + " y values");
}

void check_data(const ScatterPlot& plot, const DataRange& range) {
  if (range.shown > 0) return;
  if (plot.log_x && !any_positive(plot, true))
    throw std::invalid_argument("plot: log x axis but no positive x values to show");
  if (plot.log_y && !any_positive(plot, false))
    throw std::invalid_argument("plot: log y axis but no positive y values to show");
  if (plot.log_x || plot.log_y)
    throw std::invalid_argument("plot: no point has coordinates that the log axes can show");
}

Axis make_axis(bool log, double min, double max, int target_ticks) {
  if (min > max) return linear_axis(0, 1, 5);  // no data (linear axes only): an empty frame
  return log ? log_axis(min, max) : linear_axis(min, max, std::max(2, target_ticks));
}

// Every k-th label (k = 1, 2, 5, 10, 20, ...) keeps labels `gap` pixels apart; counting
// from the step or decade index keeps 0 or 1e0 among those labelled.
long label_stride(const Axis& axis, double length, double gap) {
  const double spacing = length / axis.count;
  for (long k = 1;; k *= 10)
    for (long m : {1L, 2L, 5L})
      if (spacing * k * m >= gap || k * m >= axis.count) return k * m;
}

struct Placed {
  std::vector<PlacedTick> ticks;
  std::vector<std::pair<int, std::string>> labels;  // pixel and text
};

// `from` is the pixel of the axis's low end, `to` of its high end.
Placed place_ticks(const Axis& axis, int from, int to, double label_gap) {
  const double length = std::abs(to - from);
  const long stride = label_stride(axis, length, label_gap);
  const bool minor = axis.log && length / axis.count >= kMinorTicksFrom;
  // Unlabelled major ticks go too when they would crowd into a solid band.
  const bool all_major = length / axis.count >= 4;
  Placed placed;
  long index = static_cast<long>(axis.first);
  for (const Tick& t : axis.ticks) {
    if (!t.major && !minor) continue;
    const bool labelled = t.major && index++ % stride == 0;  // majors count up from axis.first
    if (t.major && !labelled && !all_major) continue;
    const int pixel = from + static_cast<int>(std::lround(t.at * (to - from)));
    placed.ticks.push_back({pixel, t.major});
    if (labelled) placed.labels.emplace_back(pixel, t.label);
  }
  // A stride past the last index labels nothing: label the low end instead.
  if (placed.labels.empty())
    placed.labels.emplace_back(from, axis.ticks.front().label);
  return placed;
}

int widest(const std::vector<std::pair<int, std::string>>& labels) {
  int w = 0;
  for (const auto& [pixel, text] : labels) w = std::max(w, font::text_width(text));
  return w;
}

// How many shown points and joining segments of the plot fall inside `box`.
int covered(const ScatterPlot& plot, const Layout& layout, const Rect& box) {
  // A marker reaches a few pixels past its centre.
  const Rect reach{box.left - 4, box.top - 4, box.right + 4, box.bottom + 4};
  int count = 0;
  for (const Series& s : plot.series) {
    bool have_previous = false;
    std::pair<int, int> previous;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!layout.shown(s.x[i], s.y[i])) continue;
      const auto p = layout.pixel(s.x[i], s.y[i]);
      count += reach.contains(p.first, p.second);
      if (s.line && have_previous) {
        // Walk the segment in steps of at most two pixels.
        const int steps = std::max(1, std::max(std::abs(p.first - previous.first), std::abs(p.second - previous.second)) / 2);
        for (int k = 1; k < steps; ++k) {
          const int x = previous.first + (p.first - previous.first) * k / steps;
          const int y = previous.second + (p.second - previous.second) * k / steps;
          if (box.contains(x, y)) {
            ++count;
            break;
          }
        }
      }
      previous = p;
      have_previous = true;
    }
  }
  return count;
}

void place_legend(const ScatterPlot& plot, Layout& layout) {
  int label_width = 0;
  for (std::size_t i = 0; i < plot.series.size(); ++i)
    if (!plot.series[i].label.empty()) {
      layout.legend_series.push_back(i);
      label_width = std::max(label_width, font::text_width(plot.series[i].label));
    }
  if (layout.legend_series.empty()) return;
  const int w = 2 * kLegendPadding + kLegendSwatch + kLegendPadding + label_width;
  const int h = 2 * kLegendPadding + kLegendRow * static_cast<int>(layout.legend_series.size()) - 4;
  const Rect& f = layout.frame;
  const int left = f.left + kLegendInset, right = f.right - kLegendInset - w + 1;
  const int top = f.top + kLegendInset, bottom = f.bottom - kLegendInset - h + 1;
  // Preferred in this order when they cover equally many points.
  const Rect corners[] = {{right, top, right + w - 1, top + h - 1},
                          {left, top, left + w - 1, top + h - 1},
                          {right, bottom, right + w - 1, bottom + h - 1},
                          {left, bottom, left + w - 1, bottom + h - 1}};
  int best = std::numeric_limits<int>::max();
  for (const Rect& r : corners) {
    const int c = covered(plot, layout, r);
    if (c < best) {
      best = c;
      layout.legend = r;
    }
  }
}

}  // namespace

bool Layout::shown(double x, double y) const { return shown_on(x_axis.log, x) && shown_on(y_axis.log, y); }

std::pair<int, int> Layout::pixel(double x, double y) const {
  const double fx = x_axis.fraction(x), fy = y_axis.fraction(y);
  return {frame.left + static_cast<int>(std::lround(fx * (frame.right - frame.left))),
          frame.bottom - static_cast<int>(std::lround(fy * (frame.bottom - frame.top)))};
}

Layout make_layout(const ScatterPlot& plot, int width, int height) {
  check_sizes(plot, width, height);
  const DataRange range = data_range(plot);
  check_data(plot, range);
  Layout layout;
  layout.hidden_points = range.hidden;

  // Top down: title (twice the size where it fits), the y label, the frame.
  int y = kMargin;
  if (!plot.title.empty()) {
    const int scale = 2 * font::text_width(plot.title) <= width - 2 * kMargin ? 2 : 1;
    const int w = scale * font::text_width(plot.title);
    layout.title = {std::max(kMargin, (width - w) / 2), y, scale, plot.title};
    y += scale * kLineHeight + 8;
  }
  if (!plot.y_label.empty()) {
    layout.y_label = {kMargin, y, 1, plot.y_label};
    y += kLineHeight + 6;
  }
  layout.frame.top = y + kLineHeight / 2;  // room for half the top tick label

  // Bottom up: the note on hidden points, the x label, the x tick labels, the frame.
  y = height - 1 - kMargin;
  if (range.hidden > 0) {
    const std::string note = std::to_string(range.hidden) + (range.hidden == 1 ? " point" : " points") +
                             " not shown (not finite, or not positive on a log axis)";
    layout.note = {kMargin, y - kLineHeight + 1, 1, note};
    y -= kLineHeight + 4;
  }
  if (!plot.x_label.empty()) {
    layout.x_label = {0, y - kLineHeight + 1, 1, plot.x_label};
    y -= kLineHeight + 6;
  }
  layout.frame.bottom = y - kLineHeight - kTickLabelGap;
  if (layout.frame.bottom - layout.frame.top < kMinFrame)
    throw std::invalid_argument("plot: " + std::to_string(height) + " pixels is too short for its text");

  // The y axis first: its label widths set the left edge of the frame, hence the x axis's length.
  // About one linear tick per 50 pixels up and 90 across.
  const int frame_height = layout.frame.bottom - layout.frame.top;
  layout.y_axis = make_axis(plot.log_y, range.y_min, range.y_max, frame_height / 50);
  const Placed y_ticks = place_ticks(layout.y_axis, layout.frame.bottom, layout.frame.top, kLineHeight + 6);
  layout.frame.left = kMargin + widest(y_ticks.labels) + kTickLabelGap;
  layout.x_axis = make_axis(plot.log_x, range.x_min, range.x_max, (width - layout.frame.left - kMargin) / 90);
  // The last x label is centred on the frame's right edge: leave room for its half.
  const int last_half = font::text_width(layout.x_axis.ticks.back().label) / 2;
  layout.frame.right = width - 1 - std::max(kMargin, last_half + 2);
  if (layout.frame.right - layout.frame.left < kMinFrame)
    throw std::invalid_argument("plot: " + std::to_string(width) + " pixels is too narrow for its tick labels");
  const int widest_x = [&] {
    int w = 0;
    for (const Tick& t : layout.x_axis.ticks) w = std::max(w, font::text_width(t.label));
    return w;
  }();
  const Placed x_ticks = place_ticks(layout.x_axis, layout.frame.left, layout.frame.right, widest_x + 10);

  layout.x_ticks = x_ticks.ticks;
  layout.y_ticks = y_ticks.ticks;
  for (const auto& [pixel, text] : x_ticks.labels)
    layout.x_tick_labels.push_back({pixel - font::text_width(text) / 2, layout.frame.bottom + kTickLabelGap, 1, text});
  for (const auto& [pixel, text] : y_ticks.labels)
    layout.y_tick_labels.push_back(
        {layout.frame.left - kTickLabelGap - font::text_width(text), pixel - 3, 1, text});  // caps are 7 tall
  if (!plot.x_label.empty())
    layout.x_label.x = (layout.frame.left + layout.frame.right - font::text_width(plot.x_label)) / 2;

  place_legend(plot, layout);
  return layout;
}

}  // namespace sph::plot
