// Stacked bar charts (apps/plot/bar_chart): each segment spans its value along the axis,
// end to end from zero in stacking order, in its colour; markers, labels and notes sit
// where the layout says; the PNG reads back as rendered; bad input throws.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <unistd.h>

#include "plot/bar_chart.h"
#include "render/png_io.h"

namespace sph::plot {
namespace {

constexpr int kWidth = 640;
constexpr Colour kRed{200, 40, 40}, kBlue{40, 60, 200}, kGreen{40, 160, 60};

StackedBarChart three_bars() {
  StackedBarChart c;
  c.title = "where the step goes";
  c.x_label = "ns per particle-step";
  c.segments = {"hash", "density", "forces"};
  c.colours = {kRed, kBlue, kGreen};
  c.marker_label = "median step";
  c.bars.push_back({"dam_break/16k 1 thread", {10, 80, 90}, "2.92 ms", 175});
  c.bars.push_back({"dam_break/16k 2 threads", {5, 40, 45}, "1.62 ms (1.80x)", 95});
  StackedBar empty{"nothing", {0, 0, 0}, ""};
  empty.gap_before = true;
  c.bars.push_back(empty);
  return c;
}

Colour pixel(const std::vector<std::uint8_t>& rgba, int width, int x, int y) {
  const std::size_t at = 4 * (static_cast<std::size_t>(y) * width + x);
  return {rgba[at], rgba[at + 1], rgba[at + 2]};
}

TEST(BarChart, SegmentsSpanTheirValuesEndToEndFromZero) {
  const StackedBarChart c = three_bars();
  const int zero = value_column(c, kWidth, 0);
  const double per_unit = (value_column(c, kWidth, 100) - zero) / 100.0;
  ASSERT_GT(per_unit, 1.0);
  for (std::size_t b = 0; b < 2; ++b) {
    double before = 0;
    for (std::size_t s = 0; s < 3; ++s) {
      const PixelSpan p = segment_pixels(c, kWidth, b, s);
      const double value = c.bars[b].values[s];
      // Each end within a pixel of where its value lies; the next segment starts where it ends.
      EXPECT_NEAR(p.left, zero + before * per_unit, 1.0) << b << " " << s;
      EXPECT_NEAR(p.right - p.left, value * per_unit, 1.0) << b << " " << s;
      if (s > 0) {
        EXPECT_EQ(p.left, segment_pixels(c, kWidth, b, s - 1).right);
      }
      before += value;
    }
  }
  // Half the work, half the length: the 2-thread bar ends halfway along the 1-thread one.
  const int one = segment_pixels(c, kWidth, 0, 2).right - zero, two = segment_pixels(c, kWidth, 1, 2).right - zero;
  EXPECT_NEAR(two, one / 2.0, 1.0);
  // Bars go top down, the one after a gap further down than a row.
  const PixelSpan a = segment_pixels(c, kWidth, 0, 0), b = segment_pixels(c, kWidth, 1, 0),
                  d = segment_pixels(c, kWidth, 2, 0);
  EXPECT_GT(b.top, a.bottom);
  EXPECT_GT(d.top - b.top, b.top - a.top);
}

TEST(BarChart, EachSegmentIsDrawnInItsColourAndTheMarkerAcrossTheBar) {
  const StackedBarChart c = three_bars();
  const std::vector<std::uint8_t> rgba = render(c, kWidth);
  const int height = bar_chart_height(c, kWidth);
  ASSERT_EQ(rgba.size(), 4u * kWidth * height);
  for (std::size_t b = 0; b < 2; ++b)
    for (std::size_t s = 0; s < 3; ++s) {
      const PixelSpan p = segment_pixels(c, kWidth, b, s);
      const int y = (p.top + p.bottom) / 2;
      // Away from the markers, which are drawn over the bars.
      for (int x = p.left + 1; x < p.right - 1; ++x) {
        if (std::abs(x - value_column(c, kWidth, c.bars[b].marker)) <= 2) continue;
        ASSERT_EQ(pixel(rgba, kWidth, x, y), c.colours[s]) << "bar " << b << " segment " << s << " x " << x;
      }
    }
  // The marker: dark across the whole bar, just past its top and bottom.
  const int m = value_column(c, kWidth, 175);
  const PixelSpan p = segment_pixels(c, kWidth, 0, 0);
  for (int y = p.top - 2; y <= p.bottom + 2; ++y) {
    const Colour ink = pixel(rgba, kWidth, m, y);
    EXPECT_LT(ink[0] + ink[1] + ink[2], 150) << y;
  }
  // The empty bar draws nothing in its row inside the frame but the grid.
  const PixelSpan e = segment_pixels(c, kWidth, 2, 0);
  for (int x = value_column(c, kWidth, 0) + 2; x < value_column(c, kWidth, 170); ++x)
    for (Colour colour : c.colours) ASSERT_NE(pixel(rgba, kWidth, x, (e.top + e.bottom) / 2), colour) << x;
}

TEST(BarChart, TheAxisReachesTheLongestBarOrMarker) {
  StackedBarChart c = three_bars();
  // 180 is the longest bar: it ends inside the frame; a marker past it stretches the axis.
  const int end = segment_pixels(c, kWidth, 0, 2).right;
  EXPECT_LE(end, value_column(c, kWidth, c.bars[0].values[0] + c.bars[0].values[1] + c.bars[0].values[2]) + 1);
  c.bars[1].marker = 400;
  EXPECT_LT(segment_pixels(c, kWidth, 0, 2).right, end);
  EXPECT_GT(value_column(c, kWidth, 400), value_column(c, kWidth, 180));
}

TEST(BarChart, WritesAPngThatReadsBackAsRendered) {
  const StackedBarChart c = three_bars();
  const auto dir = std::filesystem::temp_directory_path() / ("sph_bar_chart_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "bars.png").string();
  write_png(path, c, kWidth);
  int width = 0, height = 0;
  const std::vector<std::uint8_t> back = render::read_png(path, &width, &height);
  EXPECT_EQ(width, kWidth);
  EXPECT_EQ(height, bar_chart_height(c, kWidth));
  EXPECT_EQ(back, render(c, kWidth));
  std::filesystem::remove_all(dir);
}

TEST(BarChart, RejectsBadInput) {
  StackedBarChart c = three_bars();
  EXPECT_THROW(render(c, kBarChartMinWidth - 1), std::invalid_argument);
  StackedBarChart none = c;
  none.bars.clear();
  EXPECT_THROW(render(none, kWidth), std::invalid_argument);
  StackedBarChart colours = c;
  colours.colours.pop_back();
  EXPECT_THROW(render(colours, kWidth), std::invalid_argument);
  StackedBarChart short_bar = c;
  short_bar.bars[0].values.pop_back();
  EXPECT_THROW(render(short_bar, kWidth), std::invalid_argument);
  for (double bad : {-1.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    StackedBarChart v = c;
    v.bars[1].values[1] = bad;
    EXPECT_THROW(render(v, kWidth), std::invalid_argument) << bad;
  }
  StackedBarChart marker = c;
  marker.bars[0].marker = -5;
  EXPECT_THROW(render(marker, kWidth), std::invalid_argument);
  StackedBarChart crowded = c;
  crowded.bars[0].label = std::string(60, 'x');
  EXPECT_THROW(render(crowded, kBarChartMinWidth), std::invalid_argument);
  EXPECT_THROW(segment_pixels(c, kWidth, 3, 0), std::invalid_argument);
}

}  // namespace
}  // namespace sph::plot
