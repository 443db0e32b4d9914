#include "plot/pareto_front.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace sph::plot {

std::vector<std::size_t> pareto_front(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size())
    throw std::invalid_argument("pareto_front: " + std::to_string(x.size()) + " x values but " +
                                std::to_string(y.size()) + " y values");
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b] || (x[a] == x[b] && y[a] < y[b]); });
  // Sweep in x: a point is dominated when an earlier one has a smaller y, or the same y at
  // a smaller x. best_x is the smallest x reaching the smallest y seen so far.
  std::vector<std::size_t> front;
  double best_y = std::numeric_limits<double>::infinity();
  double best_x = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i : order) {
    if (y[i] < best_y) {
      best_y = y[i];
      best_x = x[i];
      front.push_back(i);
    } else if (y[i] == best_y && x[i] == best_x) {
      front.push_back(i);  // a duplicate of the front point before it
    }
  }
  return front;
}

}  // namespace sph::plot
