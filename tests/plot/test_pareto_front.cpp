// pareto_front (apps/plot/pareto_front): hand-made sets with ties, duplicates and dominated
// points, and random sets against the definition checked pair by pair.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "plot/pareto_front.h"

namespace sph::plot {
namespace {

using Indices = std::vector<std::size_t>;

TEST(ParetoFront, EmptyAndSinglePointSets) {
  EXPECT_EQ(pareto_front({}, {}), Indices{});
  EXPECT_EQ(pareto_front({3.0}, {7.0}), Indices{0});
}

TEST(ParetoFront, ADominatedPointIsLeftOut) {
  EXPECT_EQ(pareto_front({1, 2}, {1, 2}), Indices{0});
  EXPECT_EQ(pareto_front({2, 1}, {2, 1}), Indices{1});
  // A trade-off: neither beats the other.
  EXPECT_EQ(pareto_front({1, 2}, {2, 1}), (Indices{0, 1}));
}

TEST(ParetoFront, ResultIsSortedByXWhateverTheInputOrder) {
  //                    0    1    2    3    4
  const std::vector<double> x{4.0, 1.0, 3.0, 2.0, 3.5};
  const std::vector<double> y{0.5, 4.0, 1.0, 2.0, 3.0};
  EXPECT_EQ(pareto_front(x, y), (Indices{1, 3, 2, 0}));  // 4 is beaten by 2
}

TEST(ParetoFront, TiesInOneCoordinateAreBrokenByTheOther) {
  // Same x: the smaller y wins. Same y: the smaller x wins.
  EXPECT_EQ(pareto_front({1, 1, 2, 3}, {3, 2, 2, 1}), (Indices{1, 3}));
  EXPECT_EQ(pareto_front({2, 1, 1}, {5, 5, 6}), Indices{1});
}

TEST(ParetoFront, DuplicatesOnTheFrontAreAllKeptAndDominatedDuplicatesNone) {
  EXPECT_EQ(pareto_front({1, 1, 2}, {1, 1, 0.5}), (Indices{0, 1, 2}));
  EXPECT_EQ(pareto_front({2, 2, 1}, {2, 2, 1}), Indices{2});
  EXPECT_EQ(pareto_front({5, 5, 5}, {5, 5, 5}), (Indices{0, 1, 2}));
}

TEST(ParetoFront, NonFinitePointsAreNeitherOnTheFrontNorDominating) {
  const double nan = std::nan("");
  const double inf = INFINITY;
  EXPECT_EQ(pareto_front({1, nan, 2, 0}, {2, 0, 1, -inf}), (Indices{0, 2}));
}

TEST(ParetoFront, MismatchedSizesThrow) {
  EXPECT_THROW(pareto_front({1, 2}, {1}), std::invalid_argument);
}

TEST(ParetoFront, RandomSetsMatchTheDefinition) {
  std::mt19937 rng(12345);
  // Few distinct values, so ties and duplicates are common.
  std::uniform_int_distribution<int> value(0, 6);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + trial % 25;
    std::vector<double> x(n), y(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = value(rng);
      y[i] = value(rng);
    }
    Indices expected;
    for (std::size_t i = 0; i < n; ++i) {
      bool dominated = false;
      for (std::size_t j = 0; j < n; ++j)
        dominated |= x[j] <= x[i] && y[j] <= y[i] && (x[j] < x[i] || y[j] < y[i]);
      if (!dominated) expected.push_back(i);
    }
    Indices front = pareto_front(x, y);
    for (std::size_t k = 1; k < front.size(); ++k) EXPECT_LE(x[front[k - 1]], x[front[k]]);
    std::sort(front.begin(), front.end());
    EXPECT_EQ(front, expected) << "trial " << trial;
  }
}

}  // namespace
}  // namespace sph::plot
