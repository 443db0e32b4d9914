#include "plot/canvas.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "plot/bitmap_font.h"

namespace sph::plot {

Canvas::Canvas(int width, int height, Colour background)
    : width_(width), height_(height), rgba_(static_cast<std::size_t>(width) * height * 4) {
  for (std::size_t k = 0; k < rgba_.size(); k += 4) {
    rgba_[k] = background[0];
    rgba_[k + 1] = background[1];
    rgba_[k + 2] = background[2];
    rgba_[k + 3] = 255;
  }
}

Colour Canvas::at(int x, int y) const {
  const std::size_t k = 4 * (static_cast<std::size_t>(y) * width_ + x);
  return {rgba_[k], rgba_[k + 1], rgba_[k + 2]};
}

void Canvas::set(int x, int y, Colour c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  const std::size_t k = 4 * (static_cast<std::size_t>(y) * width_ + x);
  rgba_[k] = c[0];
  rgba_[k + 1] = c[1];
  rgba_[k + 2] = c[2];
}

void Canvas::blend(int x, int y, Colour c, double coverage) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_ || !(coverage > 0)) return;
  if (coverage >= 1) return set(x, y, c);
  const std::size_t k = 4 * (static_cast<std::size_t>(y) * width_ + x);
  for (int i = 0; i < 3; ++i)
    rgba_[k + i] = static_cast<std::uint8_t>(std::lround(rgba_[k + i] + coverage * (c[i] - rgba_[k + i])));
}

// The pixel column (row) holding coordinate v, kept inside the image so that loops over
// a shape's bounding box stay short whatever its coordinates.
int Canvas::clamp_x(double v) const { return static_cast<int>(std::clamp(std::floor(v), 0.0, width_ - 1.0)); }
int Canvas::clamp_y(double v) const { return static_cast<int>(std::clamp(std::floor(v), 0.0, height_ - 1.0)); }

void Canvas::fill_rect(int x0, int y0, int x1, int y1, Colour c) {
  if (x0 > x1) std::swap(x0, x1);
  if (y0 > y1) std::swap(y0, y1);
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, width_ - 1);
  y1 = std::min(y1, height_ - 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) set(x, y, c);
}

void Canvas::outline_rect(int x0, int y0, int x1, int y1, Colour c) {
  fill_rect(x0, y0, x1, y0, c);
  fill_rect(x0, y1, x1, y1, c);
  fill_rect(x0, y0, x0, y1, c);
  fill_rect(x1, y0, x1, y1, c);
}

void Canvas::line(double x0, double y0, double x1, double y1, double thickness, Colour c) {
  const double half = 0.5 * thickness;
  const double reach = half + 1;
  const int px0 = clamp_x(std::min(x0, x1) - reach), px1 = clamp_x(std::max(x0, x1) + reach);
  const int py0 = clamp_y(std::min(y0, y1) - reach), py1 = clamp_y(std::max(y0, y1) + reach);
  const double dx = x1 - x0, dy = y1 - y0;
  const double length2 = dx * dx + dy * dy;
  for (int py = py0; py <= py1; ++py)
    for (int px = px0; px <= px1; ++px) {
      // Distance from the pixel centre to the segment; full cover within half the
      // thickness, fading to none half a pixel further out.
      const double cx = px + 0.5 - x0, cy = py + 0.5 - y0;
      const double t = length2 > 0 ? std::clamp((cx * dx + cy * dy) / length2, 0.0, 1.0) : 0.0;
      const double distance = std::hypot(cx - t * dx, cy - t * dy);
      blend(px, py, c, std::clamp(half + 0.5 - distance, 0.0, 1.0));
    }
}

void Canvas::fill_disc(double cx, double cy, double radius, Colour c) {
  const int x0 = clamp_x(cx - radius), x1 = clamp_x(cx + radius + 1);
  const int y0 = clamp_y(cy - radius), y1 = clamp_y(cy + radius + 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) <= radius) set(x, y, c);
}

void Canvas::fill_triangle(std::array<double, 2> a, std::array<double, 2> b, std::array<double, 2> c,
                           Colour colour) {
  // Which side of the edge p -> q the point r lies on (sign of the cross product).
  const auto side = [](std::array<double, 2> p, std::array<double, 2> q, double rx, double ry) {
    return (q[0] - p[0]) * (ry - p[1]) - (q[1] - p[1]) * (rx - p[0]);
  };
  const int x0 = clamp_x(std::min({a[0], b[0], c[0]})), x1 = clamp_x(std::max({a[0], b[0], c[0]}) + 1);
  const int y0 = clamp_y(std::min({a[1], b[1], c[1]})), y1 = clamp_y(std::max({a[1], b[1], c[1]}) + 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double rx = x + 0.5, ry = y + 0.5;
      const double s0 = side(a, b, rx, ry), s1 = side(b, c, rx, ry), s2 = side(c, a, rx, ry);
      // Inside when on the same side of all three edges, whichever way the corners wind.
      if ((s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0)) set(x, y, colour);
    }
}

void Canvas::text(int x, int y, std::string_view text, Colour c, int scale) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const font::Glyph& g = font::glyph(text[i]);
    const int left = x + static_cast<int>(i) * font::kAdvance * scale;
    for (int row = 0; row < font::kGlyphHeight; ++row)
      for (int column = 0; column < font::kGlyphWidth; ++column)
        if (font::ink(g, column, row))
          fill_rect(left + column * scale, y + row * scale, left + (column + 1) * scale - 1,
                    y + (row + 1) * scale - 1, c);
  }
}

}  // namespace sph::plot
