// Renormalised kernel gradients for the SPH pressure force (solver.pressure_gradient_correction).
#include <algorithm>
#include <cmath>

#include "fluids/system.h"

namespace sph {

namespace {
// In a full neighbourhood m_i (below) is about 0.95 on a lattice at h = 2 spacings and 0.91
// in the packing a resting column settles into. Near a free surface it falls; it counts as at
// least this much there, so a surface particle's pressure is amplified at most 1 / floor.
constexpr Real kMomentFloor = 0.7;
}  // namespace

Real System::corrected_pressure(Real pressure, Real moment_trace) {
  return pressure / std::max(moment_trace / 3, kMomentFloor);
}

// The discrete gradient sum_j V_j (p_j - p_i) grad W_ij of a linear field is M_i grad p, with
// M_i = sum_j V_j grad W_ij (x_j - x_i)^T and V_j = m_j / rho_j; M_i would be the identity in
// the continuum. Each particle's pressure in the force is divided by m_i = tr(M_i) / 3 (the
// isotropic part of Bonet and Lok's 1999 correction), which makes that sum exact for a
// linear field in an isotropic neighbourhood. With the spiky kernel, grad W_ij =
// -3c (h - r)^2 / r (x_i - x_j), so tr(M_i) = sum_j V_j 3c (h - r)^2 r. The full matrix
// correction, L_i = M_i^-1, was measured too: its anisotropic part pumps energy into a
// resting column (docs/validation.md, "Hydrostatic column"). Mirror images (of the neighbours
// and of i) enter as they do in the force pass.
void System::compute_pressure_corrections() {
#if defined(__AVX2__)
  if (all_in_pressure_) return uniform_pressure_corrections();
#endif
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  force_pressure_.resize(n);
  correction_input_.resize(n);
  VolumeInput* in = correction_input_.data();
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h / scale * kImageBoundSlack;
  const Real three_c = -spiky_.gradient_coefficient;  // 3c
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  const bool all_in_pressure = all_in_pressure_;
  auto in_pressure = [&](Index j) { return all_in_pressure || materials_[p.material[j]].takes_part_in_pressure; };
#pragma omp parallel
  {
    // V_j once per particle, not once per pair (a division each).
#pragma omp for schedule(static)
    for (Index i = 0; i < n; ++i)
      in[i] = {p.position[i].x(), p.position[i].y(), p.position[i].z(), p.mass[i] / p.density[i]};
#pragma omp for schedule(static)
    for (Index i = 0; i < n; ++i) {
      if (!in_pressure(i)) {
        force_pressure_[i] = 0;  // (no pressure force reads it)
        continue;
      }
      const Vec3& xi = p.position[i];
      Real trace = 0;
      // Neighbour j at x_j: itself or its mirror image.
      // (r as the force pass measures it: the offset in metres, then its norm.)
      auto add_neighbour = [&](Index j, const Vec3& xj) {
        const Real r = ((xj - xi) * scale).norm();
        if (r >= h || r <= 0) return;
        trace += in[j].volume * three_c * (h - r) * (h - r) * r;
      };
      for (std::uint32_t k = offset[i]; k < ends[i]; ++k)
        if (in_pressure(index[k])) add_neighbour(index[k], p.position[index[k]]);
      WallList near;
      const int walls = walls_near(i, near);
      for (int w = 0; w < walls; ++w) {
        const Real di = near[w].distance(xi);
        add_neighbour(i, near[w].mirror(xi));
        for (std::uint32_t k = offset[i]; k < ends[i]; ++k) {
          const Index j = index[k];
          if (in_pressure(j) && di + near[w].distance(p.position[j]) < image_bound)
            add_neighbour(j, near[w].mirror(p.position[j]));
        }
      }
      force_pressure_[i] = corrected_pressure(p.pressure[i], trace);
    }
  }
}

}  // namespace sph
