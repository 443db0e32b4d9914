// The plot raster (apps/plot/canvas): shapes land on the pixels their coordinates name,
// drawing off the image is clipped, and text draws each character's glyph.
#include <gtest/gtest.h>

#include "plot/bitmap_font.h"
#include "plot/canvas.h"

namespace sph::plot {
namespace {

constexpr Colour kWhite{255, 255, 255};
constexpr Colour kRed{200, 20, 20};

int count(const Canvas& canvas, Colour c) {
  int n = 0;
  for (int y = 0; y < canvas.height(); ++y)
    for (int x = 0; x < canvas.width(); ++x) n += canvas.at(x, y) == c;
  return n;
}

TEST(Canvas, StartsAsOpaqueBackground) {
  const Canvas canvas(7, 5, {1, 2, 3});
  ASSERT_EQ(canvas.rgba().size(), 7u * 5 * 4);
  for (std::size_t k = 0; k < canvas.rgba().size(); k += 4) {
    EXPECT_EQ(canvas.rgba()[k], 1);
    EXPECT_EQ(canvas.rgba()[k + 3], 255);
  }
}

TEST(Canvas, RectanglesAreInclusiveAndClipped) {
  Canvas canvas(20, 20, kWhite);
  canvas.fill_rect(12, 13, 10, 11, kRed);  // corners in either order
  EXPECT_EQ(count(canvas, kRed), 3 * 3);
  EXPECT_EQ(canvas.at(10, 11), kRed);
  EXPECT_EQ(canvas.at(12, 13), kRed);
  canvas.fill_rect(-100, -100, 1000, 1000, kRed);
  EXPECT_EQ(count(canvas, kRed), 400);
}

TEST(Canvas, AThickLineCoversItsSegmentAndNothingFarFromIt) {
  Canvas canvas(40, 40, kWhite);
  canvas.line(5.5, 5.5, 30.5, 20.5, 2, kRed);
  for (double t : {0.0, 0.25, 0.5, 0.75, 1.0})
    EXPECT_EQ(canvas.at(static_cast<int>(5.5 + 25 * t), static_cast<int>(5.5 + 15 * t)), kRed) << t;
  EXPECT_EQ(canvas.at(30, 6), kWhite);
  EXPECT_EQ(canvas.at(5, 20), kWhite);
  // The edge is blended, not a second colour: between red and white in every channel.
  bool blended = false;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      const Colour c = canvas.at(x, y);
      if (c != kRed && c != kWhite) {
        blended = true;
        EXPECT_GE(c[0], kRed[0]);
        EXPECT_GE(c[1], kRed[1]);
        EXPECT_GE(c[2], kRed[2]);
      }
    }
  EXPECT_TRUE(blended);
}

TEST(Canvas, DiscsAndTrianglesFillAroundTheirCentre) {
  Canvas canvas(30, 30, kWhite);
  canvas.fill_disc(10.5, 10.5, 3.5, kRed);
  EXPECT_EQ(canvas.at(10, 10), kRed);
  EXPECT_EQ(canvas.at(13, 10), kRed);
  EXPECT_EQ(canvas.at(14, 10), kWhite);
  EXPECT_EQ(canvas.at(13, 13), kWhite);  // a disc, not its bounding square
  Canvas triangle(30, 30, kWhite);
  triangle.fill_triangle({20.5, 16}, {16, 24}, {25, 24}, kRed);  // either winding fills
  EXPECT_EQ(triangle.at(20, 20), kRed);
  EXPECT_EQ(triangle.at(16, 17), kWhite);
  triangle.fill_triangle({5, 5}, {1, 9}, {9, 9}, kRed);
  EXPECT_EQ(triangle.at(5, 7), kRed);
}

TEST(Canvas, ShapesOffTheImageAreClipped) {
  Canvas canvas(10, 10, kWhite);
  canvas.line(-50, -50, 60, 60, 2, kRed);
  canvas.fill_disc(-5, 5, 3, kRed);
  canvas.fill_triangle({-20, 0}, {-10, 0}, {-15, 5}, kRed);
  canvas.text(-100, 500, "clipped", kRed);
  EXPECT_EQ(canvas.at(5, 5), kRed);
  EXPECT_EQ(canvas.at(0, 5), kWhite);
}

TEST(Canvas, TextDrawsEachGlyphAtItsAdvance) {
  for (char c = '!'; c <= '~'; ++c) {
    Canvas canvas(font::kAdvance, font::kGlyphHeight, kWhite);
    canvas.text(0, 0, std::string(1, c), kRed);
    EXPECT_GT(count(canvas, kRed), 0) << "'" << c << "'";
    for (int row = 0; row < font::kGlyphHeight; ++row)
      for (int column = 0; column < font::kGlyphWidth; ++column)
        EXPECT_EQ(canvas.at(column, row) == kRed, font::ink(font::glyph(c), column, row));
  }
  Canvas scaled(40, 40, kWhite);
  scaled.text(3, 4, "||", kRed, 2);
  EXPECT_EQ(count(scaled, kRed), 2 * 7 * 4);  // two bars of 7 font pixels, each 2 x 2
  EXPECT_EQ(scaled.at(3 + 2 * 2, 4), kRed);
  EXPECT_EQ(scaled.at(3 + 2 * (font::kAdvance + 2), 4), kRed);
}

}  // namespace
}  // namespace sph::plot
