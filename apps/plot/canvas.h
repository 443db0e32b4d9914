// An RGBA raster with the few primitives a plot needs: rectangles, anti-aliased thick
// lines, filled discs and triangles, and text in the built-in bitmap font. Everything is
// clipped to the image, so callers may draw partly outside it.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

namespace sph::plot {

using Colour = std::array<std::uint8_t, 3>;

class Canvas {
 public:
  Canvas(int width, int height, Colour background);

  int width() const { return width_; }
  int height() const { return height_; }
  // RGBA, top row first, alpha always 255.
  const std::vector<std::uint8_t>& rgba() const { return rgba_; }
  Colour at(int x, int y) const;

  void set(int x, int y, Colour c);
  // Mixes `c` over the pixel with weight `coverage` in [0, 1].
  void blend(int x, int y, Colour c, double coverage);
  // Corners inclusive, in either order.
  void fill_rect(int x0, int y0, int x1, int y1, Colour c);
  void outline_rect(int x0, int y0, int x1, int y1, Colour c);
  // Coordinates (finite) are continuous: pixel (i, j) covers [i, i+1) x [j, j+1), so the centre of
  // pixel (i, j) is (i + 0.5, j + 0.5). Coverage falls off over one pixel at the edge.
  void line(double x0, double y0, double x1, double y1, double thickness, Colour c);
  // Hard-edged (no anti-aliasing), so a marker's pixels carry exactly its colour.
  void fill_disc(double cx, double cy, double radius, Colour c);
  void fill_triangle(std::array<double, 2> a, std::array<double, 2> b, std::array<double, 2> c, Colour colour);
  // `text` with its top-left corner at (x, y), each font pixel drawn as scale x scale.
  void text(int x, int y, std::string_view text, Colour c, int scale = 1);

 private:
  int clamp_x(double v) const;
  int clamp_y(double v) const;

  int width_, height_;
  std::vector<std::uint8_t> rgba_;
};

}  // namespace sph::plot
