#include "plot/bar_chart.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "plot/axis.h"
#include "plot/bitmap_font.h"
#include "render/png_io.h"

namespace sph::plot {
namespace {

constexpr Colour kBackground{255, 255, 255};
constexpr Colour kInk{30, 30, 30};
constexpr Colour kMajorGrid{222, 222, 222};
constexpr int kMargin = 10;        // around the whole image
constexpr int kLine = font::kGlyphHeight;
constexpr int kRow = 16;           // pixels per bar
constexpr int kThickness = 10;     // of a bar, centred in its row
constexpr int kGroupGap = 8;       // above a bar with gap_before
constexpr int kPadding = 4;        // between the frame and the first and last bars
constexpr int kTextGap = 6;        // between a bar's label or note and the frame
constexpr int kSwatch = 10;        // legend swatches, square
constexpr int kLegendRow = 14;
constexpr int kLegendSpacing = 16;  // between legend entries
constexpr int kTick = 6;
constexpr int kMinFrame = 60;      // the narrowest frame worth drawing

struct LegendEntry {
  int x = 0, y = 0;     // the swatch's top-left pixel
  std::size_t segment;  // == segments.size(): the markers' entry
};

// Where everything goes at a given width: shared by render(), segment_pixels() and
// value_column(), so a value lands on the same column in each.
struct BarLayout {
  Axis axis;
  int left = 0, right = 0, top = 0, bottom = 0;  // the frame, inclusive
  std::vector<int> bar_top;                      // each bar's top row
  std::vector<LegendEntry> legend;
  int x_label_y = 0, height = 0;
  int column(double v) const {
    return left + static_cast<int>(std::lround(axis.fraction(v) * (right - left)));
  }
};

void check(const StackedBarChart& chart, int width) {
  if (width < kBarChartMinWidth)
    throw std::invalid_argument("bar chart: " + std::to_string(width) + " pixels is too narrow (at least " +
                                std::to_string(kBarChartMinWidth) + ")");
  if (chart.bars.empty()) throw std::invalid_argument("bar chart: no bars");
  if (chart.colours.size() != chart.segments.size())
    throw std::invalid_argument("bar chart: " + std::to_string(chart.segments.size()) + " segments but " +
                                std::to_string(chart.colours.size()) + " colours");
  for (const StackedBar& b : chart.bars) {
    if (b.values.size() != chart.segments.size())
      throw std::invalid_argument("bar chart: bar \"" + b.label + "\" has " + std::to_string(b.values.size()) +
                                  " values for " + std::to_string(chart.segments.size()) + " segments");
    for (double v : b.values)
      if (!std::isfinite(v) || v < 0)
        throw std::invalid_argument("bar chart: bar \"" + b.label + "\" has a value that is negative or not finite");
    if (!std::isnan(b.marker) && (!std::isfinite(b.marker) || b.marker < 0))
      throw std::invalid_argument("bar chart: bar \"" + b.label + "\" has a marker that is negative or not finite");
  }
}

BarLayout make_bar_layout(const StackedBarChart& chart, int width) {
  check(chart, width);
  BarLayout l;
  double largest = 0;
  int label_width = 0, note_width = 0;
  for (const StackedBar& b : chart.bars) {
    double total = 0;
    for (double v : b.values) total += v;
    largest = std::max(largest, total);
    if (!std::isnan(b.marker)) largest = std::max(largest, b.marker);
    label_width = std::max(label_width, font::text_width(b.label));
    note_width = std::max(note_width, font::text_width(b.note));
  }
  l.axis = linear_axis(0, largest > 0 ? largest : 1, 6);
  l.left = kMargin + label_width + (label_width > 0 ? kTextGap : 0);
  l.right = width - 1 - kMargin - note_width - (note_width > 0 ? kTextGap : 0);
  if (l.right - l.left < kMinFrame)
    throw std::invalid_argument("bar chart: the labels and notes leave no room for bars at " + std::to_string(width) +
                                " pixels");

  // Title, then the legend's entries left to right, wrapping within the width.
  int y = kMargin + (chart.title.empty() ? 0 : kLine + kTextGap);
  int x = kMargin;
  const std::size_t entries = chart.segments.size() + (chart.marker_label.empty() ? 0 : 1);
  for (std::size_t e = 0; e < entries; ++e) {
    const std::string& text = e < chart.segments.size() ? chart.segments[e] : chart.marker_label;
    const int entry_width = kSwatch + 4 + font::text_width(text);
    if (x > kMargin && x + entry_width > width - kMargin) x = kMargin, y += kLegendRow;
    l.legend.push_back({x, y, e});
    x += entry_width + kLegendSpacing;
  }
  if (entries > 0) y += kLegendRow;
  l.top = y + kTextGap;

  // The bars, top down.
  int row = l.top + 1 + kPadding;
  for (const StackedBar& b : chart.bars) {
    if (b.gap_before && !l.bar_top.empty()) row += kGroupGap;
    l.bar_top.push_back(row + (kRow - kThickness) / 2);
    row += kRow;
  }
  l.bottom = row + kPadding;
  l.x_label_y = l.bottom + kTick + kLine + kTextGap;
  l.height = l.x_label_y + (chart.x_label.empty() ? 0 : kLine) + kMargin;
  return l;
}

PixelSpan span_of(const StackedBarChart& chart, const BarLayout& l, std::size_t bar, std::size_t segment) {
  double before = 0;
  for (std::size_t k = 0; k < segment; ++k) before += chart.bars[bar].values[k];
  const int top = l.bar_top[bar];
  return {l.column(before), l.column(before + chart.bars[bar].values[segment]), top, top + kThickness - 1};
}

}  // namespace

int bar_chart_height(const StackedBarChart& chart, int width) { return make_bar_layout(chart, width).height; }

std::vector<std::uint8_t> render(const StackedBarChart& chart, int width) {
  const BarLayout l = make_bar_layout(chart, width);
  Canvas canvas(width, l.height, kBackground);
  for (const Tick& t : l.axis.ticks) {
    const int c = l.column(t.value);
    canvas.fill_rect(c, l.top + 1, c, l.bottom - 1, kMajorGrid);
  }
  canvas.outline_rect(l.left, l.top, l.right, l.bottom, kInk);
  for (const Tick& t : l.axis.ticks) {
    const int c = l.column(t.value);
    canvas.fill_rect(c, l.bottom - kTick, c, l.bottom, kInk);
    canvas.text(c - font::text_width(t.label) / 2, l.bottom + kTick, t.label, kInk);
  }
  for (std::size_t b = 0; b < chart.bars.size(); ++b) {
    const StackedBar& bar = chart.bars[b];
    for (std::size_t s = 0; s < bar.values.size(); ++s) {
      const PixelSpan p = span_of(chart, l, b, s);
      if (p.right > p.left) canvas.fill_rect(p.left, p.top, p.right - 1, p.bottom, chart.colours[s]);
    }
    const int text_y = l.bar_top[b] + (kThickness - kLine) / 2 + 1;
    canvas.text(l.left - kTextGap - font::text_width(bar.label), text_y, bar.label, kInk);
    canvas.text(l.right + kTextGap, text_y, bar.note, kInk);
    if (!std::isnan(bar.marker)) {
      const int c = l.column(bar.marker);
      canvas.fill_rect(c - 1, l.bar_top[b] - 2, c, l.bar_top[b] + kThickness + 1, kInk);
    }
  }
  for (const LegendEntry& e : l.legend) {
    if (e.segment < chart.segments.size()) {
      canvas.fill_rect(e.x, e.y, e.x + kSwatch - 1, e.y + kSwatch - 1, chart.colours[e.segment]);
      canvas.text(e.x + kSwatch + 4, e.y + 1, chart.segments[e.segment], kInk);
    } else {
      canvas.fill_rect(e.x + kSwatch / 2 - 1, e.y - 1, e.x + kSwatch / 2, e.y + kSwatch, kInk);
      canvas.text(e.x + kSwatch + 4, e.y + 1, chart.marker_label, kInk);
    }
  }
  canvas.text(kMargin, kMargin, chart.title, kInk);
  canvas.text((l.left + l.right - font::text_width(chart.x_label)) / 2, l.x_label_y, chart.x_label, kInk);
  return canvas.rgba();
}

void write_png(const std::string& path, const StackedBarChart& chart, int width) {
  const std::vector<std::uint8_t> rgba = render(chart, width);
  render::write_png(path, width, static_cast<int>(rgba.size() / 4 / width), rgba);
}

PixelSpan segment_pixels(const StackedBarChart& chart, int width, std::size_t bar, std::size_t segment) {
  const BarLayout l = make_bar_layout(chart, width);
  if (bar >= chart.bars.size() || segment >= chart.segments.size())
    throw std::invalid_argument("segment_pixels: no bar " + std::to_string(bar) + ", segment " +
                                std::to_string(segment));
  return span_of(chart, l, bar, segment);
}

int value_column(const StackedBarChart& chart, int width, double value) {
  return make_bar_layout(chart, width).column(value);
}

}  // namespace sph::plot
