// Uniform-grid spatial hash (counting sort) and the neighbour lists built from it.
#include "common/spatial_hash.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace sph {

namespace {
// Cells are made this much (relatively) wider than asked. Cell coordinates carry a rounding
// error of a few ulps of (x - lo) / cell_size; without slack, two particles a hair closer
// than cell_size could land two cells apart and be missed. With it, |x_i - x_j| < cell_size
// always means adjacent cells, for up to kMaxCellsPerAxis cells on an axis.
constexpr double kCellSlack = 1e-8;
constexpr double kMaxCellsPerAxis = double(1 << 20);
// Bound on the cell count: keeps cell indices in int and the cell table under ~1 GiB, and
// turns a far too small cell size into an error instead of an enormous allocation.
constexpr double kMaxCells = double(1 << 28);
}  // namespace

void SpatialHash::configure(const Vec3& lo, const Vec3& hi, Real cell_size) {
  if (!lo.allFinite() || !hi.allFinite())
    throw std::invalid_argument("SpatialHash::configure: domain bounds must be finite");
  if (!(cell_size > 0) || !std::isfinite(cell_size))
    throw std::invalid_argument("SpatialHash::configure: cell size must be positive and finite");
  std::array<int, 3> dims{};
  double cells = 1;
  for (int a = 0; a < 3; ++a) {
    if (hi[a] < lo[a]) throw std::invalid_argument("SpatialHash::configure: hi < lo");
    const double n = std::max(1.0, std::ceil((hi[a] - lo[a]) / (cell_size * (1 + kCellSlack))));
    cells *= n;
    if (cells > kMaxCells || n > kMaxCellsPerAxis)
      throw std::invalid_argument(
          "SpatialHash::configure: more than 2^28 cells or 2^20 on an axis (cell size too small)");
    dims[a] = static_cast<int>(n);
  }
  lo_ = lo;
  cell_size_ = cell_size;
  inv_cell_size_ = 1.0 / (cell_size * (1 + kCellSlack));
  dims_ = dims;
  cell_start_.assign(static_cast<std::size_t>(cells) + 1, 0);
  sorted_.clear();
  particle_cell_.clear();
}

std::array<int, 3> SpatialHash::cell_coords(const Vec3& p) const {
  std::array<int, 3> c;
  for (int a = 0; a < 3; ++a) {
    const Real t = (p[a] - lo_[a]) * inv_cell_size_;
    if (!(t >= 0))  // below the grid, or NaN: cell 0
      c[a] = 0;
    else if (t >= dims_[a])  // above the grid (or +inf): last cell
      c[a] = dims_[a] - 1;
    else
      c[a] = static_cast<int>(t);  // t in [0, dims): truncation is floor and cannot overflow
  }
  return c;
}

void SpatialHash::build(const std::vector<Vec3>& positions) {
  if (positions.size() > static_cast<std::size_t>(std::numeric_limits<Index>::max()))
    throw std::invalid_argument("SpatialHash::build: too many particles for Index");
  const Index n = static_cast<Index>(positions.size());
  const int cells = dims_[0] * dims_[1] * dims_[2];
  particle_cell_.resize(n);
#pragma omp parallel for schedule(static) if (n > 4096)
  for (Index i = 0; i < n; ++i) particle_cell_[i] = cell_index(cell_coords(positions[i]));

  // Counting sort, without a second table: count, exclusive prefix sum, scatter (which
  // advances each start to its cell's end), then shift the table one cell to the right.
  cell_start_.assign(static_cast<std::size_t>(cells) + 1, 0);
  for (Index i = 0; i < n; ++i) ++cell_start_[particle_cell_[i]];
  int sum = 0;
  for (int c = 0; c <= cells; ++c) {
    const int count = cell_start_[c];
    cell_start_[c] = sum;
    sum += count;
  }
  sorted_.resize(n);
  for (Index i = 0; i < n; ++i) sorted_[cell_start_[particle_cell_[i]]++] = i;  // ascending i: stable
  for (int c = cells; c > 0; --c) cell_start_[c] = cell_start_[c - 1];
  cell_start_[0] = 0;
}

void SpatialHash::query_aabb(const Vec3& lo, const Vec3& hi, std::vector<Index>& out) const {
  for (int a = 0; a < 3; ++a)
    if (lo[a] > hi[a]) return;  // empty box (a NaN bound fails this test and is clamped below)
  const auto c0 = cell_coords(lo), c1 = cell_coords(hi);
  for (int z = c0[2]; z <= c1[2]; ++z)
    for (int y = c0[1]; y <= c1[1]; ++y) {
      const int first = cell_index({c0[0], y, z}), last = cell_index({c1[0], y, z});
      out.insert(out.end(), sorted_.begin() + cell_start_[first], sorted_.begin() + cell_start_[last + 1]);
    }
}

void build_neighbour_list(const SpatialHash& hash, const std::vector<Vec3>& positions, Real radius,
                          NeighbourList& out) {
  const std::vector<Index>& order = hash.sorted_indices();
  if (order.size() != positions.size())
    throw std::invalid_argument("build_neighbour_list: the hash was built from another particle set");
  // Half the cell slack is accepted over cell_size, so a radius computed along another path
  // (and an ulp larger) is not refused; the lists stay exact (see kCellSlack).
  if (!(radius <= hash.cell_size() * (1 + 0.5 * kCellSlack)))
    throw std::invalid_argument("build_neighbour_list: radius larger than the hash cell size (or NaN)");
  const Index n = static_cast<Index>(positions.size());
  const Real radius2 = radius * radius;

  // Particles are visited in hash order, and their positions gathered into that order once
  // (one allocation per call), so that the candidates of a row of cells are contiguous in
  // memory. Each particle writes only its own slots, so the thread count cannot change the
  // result.
  std::vector<Vec3> x(n);
#pragma omp parallel for schedule(static)
  for (Index k = 0; k < n; ++k) x[k] = positions[order[k]];

  out.offset.assign(static_cast<std::size_t>(n) + 1, 0);
#pragma omp parallel for schedule(static)
  for (Index k = 0; k < n; ++k) {
    const Vec3 xi = x[k];
    std::uint32_t count = 0;
    hash.for_each_candidate_slot(xi, [&](int s) { count += (s != k) & ((xi - x[s]).squaredNorm() < radius2); });
    out.offset[order[k] + 1] = count;
  }

  std::uint64_t total = 0;
  for (Index i = 0; i < n; ++i) {
    total += out.offset[i + 1];
    if (total > std::numeric_limits<std::uint32_t>::max())
      throw std::length_error("build_neighbour_list: more than 2^32 neighbour entries");
    out.offset[i + 1] = static_cast<std::uint32_t>(total);
  }
  out.index.resize(total);
  out.distance.resize(total);

#pragma omp parallel for schedule(static)
  for (Index k = 0; k < n; ++k) {
    const Vec3 xi = x[k];
    Index* index = out.index.data() + out.offset[order[k]];
    Real* distance = out.distance.data() + out.offset[order[k]];
    hash.for_each_candidate_slot(xi, [&](int s) {
      const Real d2 = (xi - x[s]).squaredNorm();
      if (s != k && d2 < radius2) {
        *index++ = order[s];
        *distance++ = std::sqrt(d2);
      }
    });
  }
}

}  // namespace sph
