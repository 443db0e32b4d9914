// Axis ranges and ticks (apps/plot/axis): log axes span whole decades around the data with
// minor ticks at 2..9, linear axes round steps; fraction() puts the ticks where they say.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "plot/axis.h"

namespace sph::plot {
namespace {

std::vector<std::string> major_labels(const Axis& axis) {
  std::vector<std::string> labels;
  for (const Tick& t : axis.ticks)
    if (t.major) labels.push_back(t.label);
  return labels;
}

TEST(LogAxis, SpansTheWholeDecadesAroundTheData) {
  const Axis axis = log_axis(0.003, 450);
  EXPECT_EQ(axis.low, 1e-3);
  EXPECT_EQ(axis.high, 1e3);
  EXPECT_EQ(major_labels(axis), (std::vector<std::string>{"1e-3", "1e-2", "1e-1", "1e0", "1e1", "1e2", "1e3"}));
}

TEST(LogAxis, DataOnExactDecadesIsNotWidened) {
  const Axis axis = log_axis(1e-2, 1e2);
  EXPECT_EQ(axis.low, 1e-2);
  EXPECT_EQ(axis.high, 1e2);
  // ... except a single decade, which gets one either side.
  const Axis single = log_axis(100, 100);
  EXPECT_EQ(single.low, 10);
  EXPECT_EQ(single.high, 1000);
  const Axis one = log_axis(3, 3);
  EXPECT_EQ(one.low, 1);
  EXPECT_EQ(one.high, 10);
}

TEST(LogAxis, MinorTicksAtTwoToNineTimesEachDecade) {
  const Axis axis = log_axis(2, 50);
  ASSERT_EQ(axis.ticks.size(), 3u + 2 * 8);
  int minor = 0;
  for (const Tick& t : axis.ticks) {
    EXPECT_NEAR(t.at, axis.fraction(t.value), 1e-12) << t.value;
    if (!t.major) {
      ++minor;
      EXPECT_TRUE(t.label.empty());
    }
  }
  EXPECT_EQ(minor, 16);
  EXPECT_EQ(axis.ticks[1].value, 2);
  EXPECT_NEAR(axis.ticks[1].at, std::log10(2.0) / 2, 1e-12);
}

TEST(LogAxis, FractionIsLinearInTheExponent) {
  const Axis axis = log_axis(1e-3, 1e3);
  EXPECT_DOUBLE_EQ(axis.fraction(1e-3), 0);
  EXPECT_DOUBLE_EQ(axis.fraction(1), 0.5);
  EXPECT_DOUBLE_EQ(axis.fraction(1e3), 1);
  EXPECT_DOUBLE_EQ(axis.fraction(1e-2) - axis.fraction(1e-3), axis.fraction(1e3) - axis.fraction(1e2));
}

TEST(LogAxis, ExtremeDecadesStayFinite) {
  const Axis axis = log_axis(1e-310, 1e300);
  EXPECT_EQ(axis.ticks.front().label, "1e-310");
  EXPECT_EQ(axis.ticks.back().label, "1e300");
  EXPECT_DOUBLE_EQ(axis.fraction(1e-5), 305.0 / 610);
}

TEST(LogAxis, RejectsNonPositiveOrNonFiniteRanges) {
  EXPECT_THROW(log_axis(0, 1), std::invalid_argument);
  EXPECT_THROW(log_axis(-1, 1), std::invalid_argument);
  EXPECT_THROW(log_axis(1, INFINITY), std::invalid_argument);
  EXPECT_THROW(log_axis(2, 1), std::invalid_argument);
}

TEST(LinearAxis, RoundStepsCoverTheData) {
  const Axis axis = linear_axis(0.3, 9.7, 5);
  EXPECT_EQ(axis.step, 2);
  EXPECT_EQ(axis.low, 0);
  EXPECT_EQ(axis.high, 10);
  EXPECT_EQ(major_labels(axis), (std::vector<std::string>{"0", "2", "4", "6", "8", "10"}));
  for (const Tick& t : axis.ticks) EXPECT_NEAR(t.at, axis.fraction(t.value), 1e-12);
}

TEST(LinearAxis, DecimalsFollowTheStepAndZeroIsNeverNegative) {
  const Axis axis = linear_axis(-0.31, 0.38, 4);
  EXPECT_DOUBLE_EQ(axis.step, 0.2);
  EXPECT_EQ(major_labels(axis), (std::vector<std::string>{"-0.4", "-0.2", "0.0", "0.2", "0.4"}));
  const Axis fine = linear_axis(0.0012, 0.0047, 4);
  EXPECT_EQ(fine.ticks.front().label, "0.001");
}

TEST(LinearAxis, HugeOrTinyValuesUseExponents) {
  EXPECT_EQ(linear_axis(1.1e6, 2.9e6, 4).ticks.front().label, "1e6");
  EXPECT_EQ(linear_axis(1.1e6, 2.9e6, 4).ticks[1].label, "1.5e6");
  EXPECT_EQ(linear_axis(3e-7, 9e-7, 3).ticks.back().label, "1e-6");
}

TEST(LinearAxis, RoundingInTheDivisionAddsNoStep) {
  EXPECT_EQ(linear_axis(0, 1.1, 11).ticks.back().label, "1.1");
  EXPECT_EQ(linear_axis(0.3, 1.1, 8).ticks.front().label, "0.3");
}

TEST(LinearAxis, EqualEndsAreWidened) {
  const Axis axis = linear_axis(5, 5, 5);
  EXPECT_LT(axis.low, 5);
  EXPECT_GT(axis.high, 5);
  const Axis zero = linear_axis(0, 0, 5);
  EXPECT_LE(zero.low, -1);
  EXPECT_GE(zero.high, 1);
}

}  // namespace
}  // namespace sph::plot
