#include "plot/scatter_plot.h"

#include <algorithm>
#include <stdexcept>

#include "plot/canvas.h"
#include "plot/layout.h"
#include "render/png_io.h"

namespace sph::plot {
namespace {

constexpr Colour kBackground{255, 255, 255};
constexpr Colour kInk{30, 30, 30};          // frame, ticks, text
constexpr Colour kNoteInk{110, 110, 110};
constexpr Colour kMajorGrid{222, 222, 222};
constexpr Colour kMinorGrid{242, 242, 242};
constexpr Colour kLegendEdge{160, 160, 160};
constexpr double kLineWidth = 2;
constexpr int kMajorTick = 6, kMinorTick = 3;

// A marker about 7 pixels across, centred on pixel (x, y).
void draw_marker(Canvas& canvas, Series::Marker marker, int x, int y, Colour c) {
  const double cx = x + 0.5, cy = y + 0.5;
  switch (marker) {
    case Series::Marker::Circle:
      canvas.fill_disc(cx, cy, 3.6, c);
      break;
    case Series::Marker::Square:
      canvas.fill_rect(x - 3, y - 3, x + 3, y + 3, c);
      break;
    case Series::Marker::Triangle:
      canvas.fill_triangle({cx, cy - 4.5}, {cx - 4.5, cy + 3.5}, {cx + 4.5, cy + 3.5}, c);
      break;
    case Series::Marker::Cross:
      canvas.line(cx - 3.5, cy - 3.5, cx + 3.5, cy + 3.5, kLineWidth, c);
      canvas.line(cx - 3.5, cy + 3.5, cx + 3.5, cy - 3.5, kLineWidth, c);
      break;
  }
}

void draw_text(Canvas& canvas, const Text& t, Colour c) {
  if (!t.text.empty()) canvas.text(t.x, t.y, t.text, c, t.scale);
}

void draw_axes(Canvas& canvas, const Layout& layout) {
  const Rect& f = layout.frame;
  // Grid first, minor under major, so the frame and ticks stay on top.
  for (bool major : {false, true}) {
    for (const PlacedTick& t : layout.x_ticks)
      if (t.major == major) canvas.fill_rect(t.pixel, f.top + 1, t.pixel, f.bottom - 1, major ? kMajorGrid : kMinorGrid);
    for (const PlacedTick& t : layout.y_ticks)
      if (t.major == major) canvas.fill_rect(f.left + 1, t.pixel, f.right - 1, t.pixel, major ? kMajorGrid : kMinorGrid);
  }
  canvas.outline_rect(f.left, f.top, f.right, f.bottom, kInk);
  // Ticks point inwards from the bottom and left edges.
  for (const PlacedTick& t : layout.x_ticks)
    canvas.fill_rect(t.pixel, f.bottom - (t.major ? kMajorTick : kMinorTick), t.pixel, f.bottom, kInk);
  for (const PlacedTick& t : layout.y_ticks)
    canvas.fill_rect(f.left, t.pixel, f.left + (t.major ? kMajorTick : kMinorTick), t.pixel, kInk);
  for (const Text& t : layout.x_tick_labels) draw_text(canvas, t, kInk);
  for (const Text& t : layout.y_tick_labels) draw_text(canvas, t, kInk);
}

void draw_series_line(Canvas& canvas, const Layout& layout, const Series& s) {
  bool have_previous = false;
  std::pair<int, int> previous;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!layout.shown(s.x[i], s.y[i])) continue;  // joined across the points not shown
    const auto p = layout.pixel(s.x[i], s.y[i]);
    if (have_previous)
      canvas.line(previous.first + 0.5, previous.second + 0.5, p.first + 0.5, p.second + 0.5, kLineWidth, s.colour);
    previous = p;
    have_previous = true;
  }
}

void draw_series_markers(Canvas& canvas, const Layout& layout, const Series& s) {
  for (std::size_t i = 0; i < s.x.size(); ++i)
    if (layout.shown(s.x[i], s.y[i])) {
      const auto [x, y] = layout.pixel(s.x[i], s.y[i]);
      draw_marker(canvas, s.marker, x, y, s.colour);
    }
}

void draw_legend(Canvas& canvas, const Layout& layout, const ScatterPlot& plot) {
  if (layout.legend.empty()) return;
  const Rect& r = layout.legend;
  canvas.fill_rect(r.left, r.top, r.right, r.bottom, kBackground);
  canvas.outline_rect(r.left, r.top, r.right, r.bottom, kLegendEdge);
  for (std::size_t row = 0; row < layout.legend_series.size(); ++row) {
    const Series& s = plot.series[layout.legend_series[row]];
    const int centre_y = r.top + kLegendPadding + 3 + kLegendRow * static_cast<int>(row);
    const int swatch = r.left + kLegendPadding;
    if (s.line)
      canvas.line(swatch, centre_y + 0.5, swatch + kLegendSwatch, centre_y + 0.5, kLineWidth, s.colour);
    if (s.markers) draw_marker(canvas, s.marker, swatch + kLegendSwatch / 2, centre_y, s.colour);
    canvas.text(swatch + kLegendSwatch + kLegendPadding, centre_y - 3, s.label, kInk);
  }
}

}  // namespace

std::vector<std::uint8_t> render(const ScatterPlot& plot, int width, int height) {
  const Layout layout = make_layout(plot, width, height);
  Canvas canvas(width, height, kBackground);
  draw_axes(canvas, layout);
  // All lines before any marker, so a front drawn over a cloud of points hides none of them.
  for (const Series& s : plot.series)
    if (s.line) draw_series_line(canvas, layout, s);
  for (const Series& s : plot.series)
    if (s.markers) draw_series_markers(canvas, layout, s);
  draw_legend(canvas, layout, plot);
  draw_text(canvas, layout.title, kInk);
  draw_text(canvas, layout.x_label, kInk);
  draw_text(canvas, layout.y_label, kInk);
  draw_text(canvas, layout.note, kNoteInk);
  return canvas.rgba();
}

void write_png(const std::string& path, const ScatterPlot& plot, int width, int height) {
  render::write_png(path, width, height, render(plot, width, height));
}

std::pair<int, int> to_pixel(const ScatterPlot& plot, int width, int height, double x, double y) {
  const Layout layout = make_layout(plot, width, height);
  if (!layout.shown(x, y))
    throw std::invalid_argument("to_pixel: (" + std::to_string(x) + ", " + std::to_string(y) +
                                ") cannot be shown on these axes");
  return layout.pixel(x, y);
}

std::size_t hidden_points(const ScatterPlot& plot) {
  std::size_t hidden = 0;
  for (const Series& s : plot.series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      hidden += !(shown_on(plot.log_x, s.x[i]) && shown_on(plot.log_y, s.y[i]));
  return hidden;
}

}  // namespace sph::plot
