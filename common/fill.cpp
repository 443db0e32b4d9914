#include "common/fill.h"

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace sph {

namespace {

// Candidate cells per axis: every k with lo + (k + 1/2) s <= hi, i.e. k <= extent/s - 1/2.
// One extra candidate absorbs rounding in extent/s; the inside test drops it.
double cells_per_axis(Real extent, Real spacing) {
  if (!(extent >= 0)) return 0;
  return std::floor(extent / spacing + 0.5) + 1;
}

}  // namespace

std::uint64_t lattice_upper_bound(const Shape& shape, Real spacing) {
  if (!(spacing > 0)) throw std::invalid_argument("lattice_upper_bound: spacing must be > 0");
  const Aabb box = shape.bounds();
  double count = 1;
  for (int i = 0; i < 3; ++i) count *= cells_per_axis(box.hi[i] - box.lo[i], spacing);
  if (!(count < 1.8e19)) return std::numeric_limits<std::uint64_t>::max();
  return static_cast<std::uint64_t>(count);
}

std::vector<Vec3> fill_lattice(const Shape& shape, Real spacing, Real jitter, std::uint64_t seed) {
  if (!(spacing > 0)) throw std::invalid_argument("fill_lattice: spacing must be > 0");
  if (!(jitter >= 0 && jitter < 1)) throw std::invalid_argument("fill_lattice: jitter must be in [0, 1)");
  const Aabb box = shape.bounds();
  std::array<long, 3> n{};
  for (int i = 0; i < 3; ++i) {
    const double c = cells_per_axis(box.hi[i] - box.lo[i], spacing);
    if (c > 1e7) throw std::length_error("fill_lattice: lattice too large");
    n[i] = static_cast<long>(c);
  }

  // One z slice per task; slices are concatenated in order, so the result does not depend
  // on the thread count. (Mesh inside tests dominate the cost.)
  std::vector<std::vector<Vec3>> slices(static_cast<std::size_t>(n[2]));
#pragma omp parallel for schedule(dynamic)
  for (long kz = 0; kz < n[2]; ++kz) {
    auto& out = slices[static_cast<std::size_t>(kz)];
    const Real z = box.lo.z() + (kz + Real(0.5)) * spacing;
    for (long ky = 0; ky < n[1]; ++ky) {
      const Real y = box.lo.y() + (ky + Real(0.5)) * spacing;
      for (long kx = 0; kx < n[0]; ++kx) {
        const Vec3 p(box.lo.x() + (kx + Real(0.5)) * spacing, y, z);
        if (shape.contains(p)) out.push_back(p);
      }
    }
  }
  std::size_t total = 0;
  for (const auto& s : slices) total += s.size();
  std::vector<Vec3> points;
  points.reserve(total);
  for (const auto& s : slices) points.insert(points.end(), s.begin(), s.end());

  if (jitter > 0) {
    std::mt19937_64 rng(seed);
    for (auto& p : points)
      for (int i = 0; i < 3; ++i) p[i] += (unit_uniform(rng()) - Real(0.5)) * jitter * spacing;
  }
  return points;
}

}  // namespace sph
