// The Pareto front of a set of (cost, error) points: the runs no other run beats on both.
#pragma once

#include <cstddef>
#include <vector>

namespace sph::plot {

// Indices of the Pareto-optimal points: those for which no other point has both x and y
// smaller or equal, one of them strictly. Sorted by x (then y, then index), so the result
// joined in order draws the front. Equal points do not dominate each other, so duplicates
// on the front are all kept. Points with a non-finite coordinate are never on the front
// and dominate nothing. Throws std::invalid_argument when x and y differ in length.
std::vector<std::size_t> pareto_front(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace sph::plot
