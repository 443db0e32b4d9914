#pragma once
// The Verlet skin test made local. The global test (SkinNeighbourLists::needs_rebuild) bounds
// every pair's relative displacement |d_j - d_i| by the box of all displacements since the
// rebuild, so a body stretched or torn apart rebuilds although no neighbourhood changed:
// the 24k tear rebuilt 66 times in 150 steps where 20 were needed. This test bins the
// rebuild's positions into cells at least a candidate radius wide and bounds the relative
// displacements cell pair by cell pair, looking at particle pairs only where the cells'
// bounds cannot clear them. It answers exactly the question the rebuild is for: may a pair
// that was no candidate (farther than the candidate radius apart at the rebuild) now be
// within the neighbour radius?
#include <array>
#include <vector>

#include "common/types.h"

namespace sph {

class LocalSkinTest {
 public:
  // Bins the positions of a rebuild (the candidates' reference) into cells a candidate
  // radius wide, and sizes what holds() works in (so that the steps between rebuilds
  // allocate nothing).
  void prepare(const std::vector<Vec3>& built_at, Real candidate_radius);
  // True when no pair farther than candidate_radius apart at built_at is within radius at
  // positions (both the same size), so the candidates built at built_at still hold every
  // neighbour. False also when it cannot tell cheaply: pairs three cells or more apart are
  // cleared only while the box of all displacements has a diagonal under
  // 2 candidate_radius - radius, and a grid of more than kMaxCellsPerParticle cells per
  // particle (scattered particles) is not built. built_at and candidate_radius must be
  // those of the last prepare() (else: false).
  bool holds(const std::vector<Vec3>& built_at, const std::vector<Vec3>& positions, Real radius,
             Real candidate_radius) const;

  static constexpr int kMaxCellsPerParticle = 8;
  std::size_t held_bytes() const;

 private:
  int cell(int x, int y, int z) const { return (z * dims_[1] + y) * dims_[0] + x; }
  struct CellBox {
    Real lo[3], hi[3];  // of the cell's particles' displacements
  };
  // Whether the boxes of cells a and b (b = a + offset) alone show that no pair of theirs
  // that was no candidate is within radius. (With AVX2, holds() computes this bound four
  // cells at a time, with the same operations: a change here goes there too.)
  static bool cells_clear(const CellBox& a, const CellBox& b, const std::array<int, 3>& offset, Real radius,
                          Real candidate_radius);
  // Whether no pair of particles of cells a and b that was no candidate is within radius.
  bool particles_hold(int a, int b, const std::vector<Vec3>& built_at, const std::vector<Vec3>& positions, Real radius,
                      Real candidate_radius) const;

  // The binning of the rebuild's positions.
  bool usable_ = false;
  Real candidate_radius_ = 0;
  Vec3 origin_ = Vec3::Zero();
  Real inv_width_ = 1;
  std::array<int, 3> dims_{0, 0, 0};
  std::vector<Index> cell_start_;  // cell c's particles: members_[cell_start_[c], cell_start_[c + 1])
  std::vector<Index> members_;
  // What holds() works in. Per cell, the box of its particles' displacements (lo x, y, z,
  // hi x, y, z), and for each of the six coordinates, that bound merged over the cells within
  // two on the other axes and, along its own, below, on the same layer, above.
  mutable std::array<std::vector<Real>, 6> box_;
  mutable std::vector<CellBox> cell_box_;  // the same boxes, one cell's together (for the pair tests)
  mutable std::array<std::array<std::vector<Real>, 3>, 6> by_side_;
  mutable std::vector<std::vector<Real>> work_;  // two per thread
  mutable std::vector<int> suspects_;  // cells whose bound over their neighbours reaches the skin
  mutable std::vector<unsigned char> is_suspect_;
};

}  // namespace sph
