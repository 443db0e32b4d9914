// The vectorised (AVX2) density and force passes of System, and the sweep of the pressure
// gradient's renormalisation, for the common case: every material takes part in pressure.
// They sum the same terms as the scalar passes (fluids/system.cpp,
// fluids/pressure_correction.cpp), four neighbours at a time; the four lanes' sums are added
// at the end, so the last bits differ from the scalar passes' (tests/golden/README.md).
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <atomic>

#include "fluids/system.h"

#include "common/neighbour_filter.h"
#include "common/simd.h"

namespace sph {

#if defined(__AVX2__)
namespace {
using simd::first_lanes;
using simd::lane_sum;
using simd::transpose4;
// A wall plane broadcast to four lanes.
struct WallLanes {
  __m256d px, py, pz, nx, ny, nz, vx, vy, vz;
  WallLanes() = default;
  // scale: the units of the positions it is given per scene unit (1, or sim_scale for metres).
  explicit WallLanes(const WallPlane& w, Real scale = 1)
      : px(_mm256_set1_pd(w.point.x() * scale)), py(_mm256_set1_pd(w.point.y() * scale)),
        pz(_mm256_set1_pd(w.point.z() * scale)),
        nx(_mm256_set1_pd(w.normal.x())), ny(_mm256_set1_pd(w.normal.y())), nz(_mm256_set1_pd(w.normal.z())),
        vx(_mm256_set1_pd(w.velocity.x())), vy(_mm256_set1_pd(w.velocity.y())), vz(_mm256_set1_pd(w.velocity.z())) {}
  // (x - point).normal, summed ((x n_x + y n_y) + z n_z).
  __m256d distance(__m256d x, __m256d y, __m256d z) const {
    return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(x, px), nx), _mm256_mul_pd(_mm256_sub_pd(y, py), ny)),
                         _mm256_mul_pd(_mm256_sub_pd(z, pz), nz));
  }
};
// The walls near particle i broadcast to four lanes, with i's distance to each.
struct NearWalls {
  WallLanes lanes[6];
  __m256d distance_i[6];
  // xi in scene units; scale as for WallLanes (the distances come in its units).
  NearWalls(const std::array<const WallPlane*, 6>& near, int count, const Vec3& xi, Real scale = 1) {
    for (int w = 0; w < count; ++w) {
      lanes[w] = WallLanes(*near[w], scale);
      distance_i[w] = _mm256_set1_pd(near[w]->distance(xi) * scale);
    }
  }
};
// Four neighbours: entries k .. k + 3 of the list, or, for a row's last 1 to 3, copies
// padded with particle i itself; `live` masks the lanes that are entries.
struct Quad {
  const Index* j;
  __m256d live;
  alignas(32) Index tail_j[4];
  void at(const Index* index, std::uint32_t k, std::uint32_t end, Index i) {
    const std::int64_t left = static_cast<std::int64_t>(end) - k;  // (at least 1)
    live = first_lanes(left);
    j = index + k;
    if (left >= 4) return;
    for (std::int64_t l = 0; l < 4; ++l) tail_j[l] = l < left ? index[k + l] : i;
    j = tail_j;
  }
};
// The squared distances a row just filtered may bring to the density pass (its thread's
// buffer: a row of more candidates is measured again from the positions).
constexpr std::uint32_t kMeasuredRow = 512;
}  // namespace

// Whether particle i (pressure pi) and every neighbour of its row [begin, end) have zero
// pressure. Then, without viscosity, each pair term of a force pass (and of the pairs' mirror
// images) is an exact zero: p_i q_j + p_j q_j = 0 times a finite kernel gradient, so the row
// sums to +0 without them. That is the common case of a solid taking part in pressure
// (pressure clamped at zero): it pushes only where it is compressed, and most of a body
// pulled, at rest or tearing has no pressure anywhere near. (NaN pressures are not zero.)
bool System::pressure_free_row(const Real* pressure, Real pi, const Index* index, std::uint32_t begin,
                               std::uint32_t end) {
  if (pi != 0) return false;
  for (std::uint32_t k = begin; k < end; ++k)
    if (pressure[index[k]] != 0) return false;
  return true;
}

// density_pressure_pass<true>, four neighbours at a time (AVX2):
// rho_i = m_i W(0) + sum_j m_j W_poly6(r_ij) + the mirror images (Muller 2003 eq. 3 with
// eq. 20), or with number_density_ m_i (W(0) + sum_j W_poly6(r_ij) + images) (Solenthaler
// and Pajarola 2008, as the scalar pass). Lanes are summed in a fixed order: the result
// depends on the neighbour order only, not on the threads.
void System::uniform_fluid_density() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius(), h2 = h * h;
  const Real image_bound = h / scale * kImageBoundSlack;
  const Real self_w = poly6_.value_r2(0);
  const Poly6Kernel poly6 = poly6_;
  const bool number_density = number_density_;
  // Each row filtered just before it is summed (start_filtering_in_density).
  const bool filter = start_filtering_in_density();
  const NeighbourList& candidates = skin_lists_.candidates();
  const Real radius2 = skin_lists_.radius() * skin_lists_.radius();
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  density_input_.resize(n);
  DensityInput* in = density_input_.data();
  static_assert(sizeof(DensityInput) == 4 * sizeof(Real), "filter_row reads x, y, z of particle j at 4j");
  const Real* packed = reinterpret_cast<const Real*>(in);
  const neighbour_filter::ThreadShares* shares = this_step_shares();
  std::atomic<bool> mixed_masses{false};  // some particle's mass is not particle 0's
#pragma omp parallel
  {
    {
      const auto [first, last] = neighbour_filter::for_each_row_particles(filter, candidates, n, neighbours_, shares);
      bool mixed = false;
      for (Index i = first; i < last; ++i) {
        in[i] = {p.position[i].x(), p.position[i].y(), p.position[i].z(), p.mass[i]};
        mixed = mixed || p.mass[i] != p.mass[0];
      }
      if (mixed) mixed_masses.store(true, std::memory_order_relaxed);
    }
#pragma omp barrier
    // A row just filtered comes with its pairs' squared distances, as the filter measured
    // them (the same operations as below, so the same bits), in this thread's buffer, and
    // they are not measured again. A row with no wall near whose neighbours all weigh m_i
    // (number density, or one mass for every particle) is summed from them alone, without
    // loading its neighbours at all.
    const bool one_mass = number_density || !mixed_masses.load(std::memory_order_relaxed);
    alignas(32) Real measured[kMeasuredRow] = {};
    // Each particle writes only its own slots.
    neighbour_filter::for_each_measured_row(
        filter, candidates, packed, radius2, n, neighbours_, shares, measured, kMeasuredRow,
        [&](Index i, const Real* d2) {
      const Vec3& xi = p.position[i];
      WallList near;
      const int walls = walls_near(i, near);
      const NearWalls nw(near.plane, walls, xi);
      const WallLanes* wall_lanes = nw.lanes;
      const __m256d* di = nw.distance_i;
      const __m256d vxi = _mm256_set1_pd(xi.x()), vyi = _mm256_set1_pd(xi.y()), vzi = _mm256_set1_pd(xi.z());
      const __m256d vscale = _mm256_set1_pd(scale), vh2 = _mm256_set1_pd(h2), vbound = _mm256_set1_pd(image_bound);
      const __m256d vc = _mm256_set1_pd(poly6.coefficient), two = _mm256_set1_pd(2.0);
      const __m256d mass_i = _mm256_set1_pd(p.mass[i]);
      __m256d acc = _mm256_setzero_pd();
      // m_j W_poly6(r^2) = m_j c (h^2 - r^2)^3 where r^2 < h^2, else 0.
      auto add = [&](__m256d r2, __m256d m, __m256d keep) {
        const __m256d d = _mm256_sub_pd(vh2, r2);
        const __m256d w = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(vc, d), d), d);
        acc = _mm256_add_pd(acc, _mm256_and_pd(_mm256_mul_pd(m, w), _mm256_and_pd(keep, _mm256_cmp_pd(r2, vh2, _CMP_LT_OQ))));
      };
      const std::uint32_t end = ends[i];
      const bool from_distances_alone = d2 && walls == 0 && one_mass;
      if (from_distances_alone) {
        const std::uint32_t count = end - offset[i];
        for (std::uint32_t k = 0; k < count; k += 4) {
          // (The lanes past the row: masked off.)
          const __m256d live = first_lanes(static_cast<std::int64_t>(count) - k);
          add(_mm256_mul_pd(_mm256_mul_pd(_mm256_loadu_pd(d2 + k), vscale), vscale), mass_i, live);
        }
      }
      Quad q;
      for (std::uint32_t k = from_distances_alone ? end : offset[i]; k < end; k += 4) {
        q.at(index, k, end, i);
        __m256d c[4];  // x, y, z, m of the four
        transpose4(_mm256_load_pd(&in[q.j[0]].x), _mm256_load_pd(&in[q.j[1]].x), _mm256_load_pd(&in[q.j[2]].x),
                   _mm256_load_pd(&in[q.j[3]].x), c);
        if (number_density) c[3] = mass_i;  // each neighbour weighs m_i
        // |x_i - x_j|^2 in scene units, as squaredNorm() sums it (or as the filter measured it,
        // the same bits: a row with walls near still needs the positions for the images),
        // then scaled to metres (as the scalar pass and the images below).
        __m256d s2;
        if (d2) {
          s2 = _mm256_loadu_pd(d2 + (k - offset[i]));
        } else {
          const __m256d dx = _mm256_sub_pd(vxi, c[0]), dy = _mm256_sub_pd(vyi, c[1]), dz = _mm256_sub_pd(vzi, c[2]);
          s2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
        }
        add(_mm256_mul_pd(_mm256_mul_pd(s2, vscale), vscale), c[3], q.live);
        for (int w = 0; w < walls; ++w) {
          const WallLanes& wl = wall_lanes[w];
          const __m256d dj = wl.distance(c[0], c[1], c[2]);
          const __m256d keep = _mm256_and_pd(q.live, _mm256_cmp_pd(_mm256_add_pd(di[w], dj), vbound, _CMP_LT_OQ));
          if (_mm256_movemask_pd(keep) == 0) continue;
          // x_i - (x_j - 2 d_j n), in scene units, then squared and scaled to metres.
          const __m256d t = _mm256_mul_pd(two, dj);
          const __m256d dx = _mm256_sub_pd(vxi, _mm256_sub_pd(c[0], _mm256_mul_pd(t, wl.nx)));
          const __m256d dy = _mm256_sub_pd(vyi, _mm256_sub_pd(c[1], _mm256_mul_pd(t, wl.ny)));
          const __m256d dz = _mm256_sub_pd(vzi, _mm256_sub_pd(c[2], _mm256_mul_pd(t, wl.nz)));
          const __m256d s2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
          add(_mm256_mul_pd(_mm256_mul_pd(s2, vscale), vscale), c[3], keep);
        }
      }
      Real rho = p.mass[i] * self_w + lane_sum(acc);
      for (int w = 0; w < walls; ++w) {  // i's own images
        const Real r2_self = (xi - near[w].mirror(xi)).squaredNorm() * scale * scale;
        if (r2_self < h2) rho += p.mass[i] * poly6.value_r2(r2_self);
      }
      p.density[i] = rho;
      const MaterialInfo& mi = materials_[p.material[i]];
      Real pressure = mi.stiffness * (rho - mi.rest_density);  // FLUIDS v.2: k_int (rho - rho_0)
      if (mi.clamp_negative_pressure && pressure < 0) pressure = 0;
      p.pressure[i] = pressure;
    });
  }
}

// force_pass<true> (every material in pressure), four neighbours (and their mirror images)
// at a time (AVX2), with 1 / rho_i out of the sum:
// a_i = 1/rho_i sum_j (m_j / rho_j) [-(p_i + p_j) grad W_spiky + mu lap W_visc (v_j - v_i)]
// (Muller 2003 eqs. 10 and 14, without the 1/2 as in force_pass). The inputs are packed so
// that a pair costs few operations: positions in metres, q_j = m_j / rho_j and p_j q_j, so
// the term is G rij + V (v_j - v_i) with G = (p_i q_j + p_j q_j) 3c (h - r)^2 / r (as grad
// W_spiky = -3c (h - r)^2 / r rij) and V = mu lap W_visc q_j, mu the materials' one
// viscosity or, kPairViscosity, the pair's mean (mu_i + mu_j) / 2. Lanes are summed in a
// fixed order: the result depends on the neighbour order only, not on the threads.
template <bool kPairViscosity>
void System::uniform_fluid_forces() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h * kImageBoundSlack;  // metres
  const SpikyKernel spiky = spiky_;
  const ViscosityKernel viscosity = viscosity_;
  const Real mu = materials_.front().viscosity;  // the pair mean of one shared value (kPairViscosity: unused)
  bool viscous = mu > 0;
  if (kPairViscosity) {
    force_viscosity_.resize(n);
    for (const MaterialInfo& m : materials_) viscous = viscous || m.viscosity > 0;
  }
  const Real* mu_of = force_viscosity_.data();
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  const WallSet box_walls = walls_.walls_at(time_);  // (for fluid_acceleration)
  force_input_.resize(n);
  ForceInput* in = force_input_.data();
  const Real* pressure = force_pressure();
  std::atomic<bool> pressure_somewhere{false};  // some particle's pressure is not zero
#pragma omp parallel
  {
    // Each particle writes only its own slots; each thread takes the same balanced run of
    // particles every step (neighbour_filter::balanced_share_start), and packs their inputs.
    const auto [first, last] = thread_run();
    bool pressure_here = false;
    for (Index i = first; i < last; ++i) {
      const Real q = p.mass[i] / p.density[i];
      in[i] = {p.position[i].x() * scale, p.position[i].y() * scale, p.position[i].z() * scale,
               p.velocity_eval[i].x(), p.velocity_eval[i].y(), p.velocity_eval[i].z(), q, pressure[i] * q};
      if (kPairViscosity) force_viscosity_[i] = materials_[p.material[i]].viscosity;
      pressure_here = pressure_here || pressure[i] != 0;
    }
    if (pressure_here) pressure_somewhere.store(true, std::memory_order_relaxed);
#pragma omp barrier
    // Without viscosity and with no pressure anywhere (a solid nowhere compressed), every row
    // is pressure-free (pressure_free_row) without looking.
    const bool rows_to_sum = viscous || pressure_somewhere.load(std::memory_order_relaxed);
    for (Index i = first; i < last; ++i) {
      const ForceInput& own = in[i];
      const Real mu_i = kPairViscosity ? mu_of[i] : mu;
      const Real pi = pressure[i], rhoi = p.density[i];
      WallList near;
      const int walls = walls_near(i, near);
      const NearWalls nw(near.plane, walls, p.position[i], scale);
      const WallLanes* wall_lanes = nw.lanes;
      const __m256d* di = nw.distance_i;
      const __m256d vxi = _mm256_set1_pd(own.x), vyi = _mm256_set1_pd(own.y), vzi = _mm256_set1_pd(own.z);
      const __m256d vvxi = _mm256_set1_pd(own.vx), vvyi = _mm256_set1_pd(own.vy), vvzi = _mm256_set1_pd(own.vz);
      const __m256d vpi = _mm256_set1_pd(pi), vh = _mm256_set1_pd(h);
      const __m256d vbound = _mm256_set1_pd(image_bound), two = _mm256_set1_pd(2.0);
      // -grad W_spiky = (3 c (h - r)^2 / r) rij; lap W_visc = 45 / (pi h^6) (h - r), times mu.
      const __m256d vgc = _mm256_set1_pd(-spiky.gradient_coefficient), vzero = _mm256_setzero_pd();
      const __m256d vlc = _mm256_set1_pd(viscous ? mu * viscosity.laplacian_coefficient : 0.0);
      const __m256d vmu_i = _mm256_set1_pd(mu_i), half = _mm256_set1_pd(0.5);
      const __m256d vlap = _mm256_set1_pd(viscosity.laplacian_coefficient);
      __m256d ax = vzero, ay = vzero, az = vzero;
      // One pair term per lane where `keep` and r < h (rij = x_i - x_j, r = |rij|, metres). The
      // padding lanes (i itself) give r = 0: there the gradient is zero, as in
      // SpikyKernel::gradient, and so is v_j - v_i.
      // lc: mu lap W_visc / (h - r), the pair's viscosity times the kernel's coefficient.
      auto add = [&](__m256d rx, __m256d ry, __m256d rz, __m256d vx, __m256d vy, __m256d vz, __m256d qj,
                     __m256d pqj, __m256d keep, __m256d lc) {
        const __m256d r2 =
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry)), _mm256_mul_pd(rz, rz));
        const __m256d r = _mm256_sqrt_pd(r2);
        const __m256d inside = _mm256_and_pd(keep, _mm256_cmp_pd(r, vh, _CMP_LT_OQ));
        const __m256d positive = _mm256_cmp_pd(r, vzero, _CMP_GT_OQ);
        const __m256d d = _mm256_sub_pd(vh, r);
        const __m256d gf = _mm256_and_pd(
            _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(vgc, d), d), _mm256_blendv_pd(vh, r, positive)), positive);
        const __m256d q = _mm256_and_pd(qj, inside);
        const __m256d g = _mm256_mul_pd(_mm256_add_pd(_mm256_mul_pd(vpi, q), _mm256_and_pd(pqj, inside)), gf);
        __m256d tx = _mm256_mul_pd(g, rx), ty = _mm256_mul_pd(g, ry), tz = _mm256_mul_pd(g, rz);
        if (viscous) {
          const __m256d v = _mm256_mul_pd(_mm256_mul_pd(lc, d), q);
          tx = _mm256_add_pd(tx, _mm256_mul_pd(v, _mm256_sub_pd(vx, vvxi)));
          ty = _mm256_add_pd(ty, _mm256_mul_pd(v, _mm256_sub_pd(vy, vvyi)));
          tz = _mm256_add_pd(tz, _mm256_mul_pd(v, _mm256_sub_pd(vz, vvzi)));
        }
        ax = _mm256_add_pd(ax, tx);
        ay = _mm256_add_pd(ay, ty);
        az = _mm256_add_pd(az, tz);
      };
      const std::uint32_t end = ends[i];
      // (Zero pressure all round: every term below is +-0, the sum stays +0.)
      const std::uint32_t begin =
          !rows_to_sum || (!viscous && pressure_free_row(pressure, pi, index, offset[i], end)) ? end : offset[i];
      Quad q;
      for (std::uint32_t k = begin; k < end; k += 4) {
        q.at(index, k, end, i);
        __m256d c[8];  // x, y, z, vx, vy, vz, q, p q of the four
        transpose4(_mm256_load_pd(&in[q.j[0]].x), _mm256_load_pd(&in[q.j[1]].x), _mm256_load_pd(&in[q.j[2]].x),
                   _mm256_load_pd(&in[q.j[3]].x), c);
        transpose4(_mm256_load_pd(&in[q.j[0]].vy), _mm256_load_pd(&in[q.j[1]].vy), _mm256_load_pd(&in[q.j[2]].vy),
                   _mm256_load_pd(&in[q.j[3]].vy), c + 4);
        __m256d lc = vlc;
        if (kPairViscosity && viscous) {  // ((mu_i + mu_j) / 2) times the coefficient
          const __m256d mu_j = _mm256_setr_pd(mu_of[q.j[0]], mu_of[q.j[1]], mu_of[q.j[2]], mu_of[q.j[3]]);
          lc = _mm256_mul_pd(_mm256_mul_pd(half, _mm256_add_pd(vmu_i, mu_j)), vlap);
        }
        add(_mm256_sub_pd(vxi, c[0]), _mm256_sub_pd(vyi, c[1]), _mm256_sub_pd(vzi, c[2]), c[3], c[4], c[5], c[6], c[7],
            q.live, lc);
        for (int w = 0; w < walls; ++w) {  // mirror images of the four across the walls near i
          const WallLanes& wl = wall_lanes[w];
          const __m256d dj = wl.distance(c[0], c[1], c[2]);
          const __m256d keep = _mm256_and_pd(q.live, _mm256_cmp_pd(_mm256_add_pd(di[w], dj), vbound, _CMP_LT_OQ));
          if (_mm256_movemask_pd(keep) == 0) continue;
          // x_j - 2 d_j n; v_j - 2 ((v_j - v_wall).n) n (free slip).
          const __m256d t = _mm256_mul_pd(two, dj);
          const __m256d dvx = _mm256_sub_pd(c[3], wl.vx), dvy = _mm256_sub_pd(c[4], wl.vy), dvz = _mm256_sub_pd(c[5], wl.vz);
          const __m256d u = _mm256_mul_pd(two, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dvx, wl.nx), _mm256_mul_pd(dvy, wl.ny)),
                                                            _mm256_mul_pd(dvz, wl.nz)));
          const __m256d rx = _mm256_sub_pd(vxi, _mm256_sub_pd(c[0], _mm256_mul_pd(t, wl.nx)));
          const __m256d ry = _mm256_sub_pd(vyi, _mm256_sub_pd(c[1], _mm256_mul_pd(t, wl.ny)));
          const __m256d rz = _mm256_sub_pd(vzi, _mm256_sub_pd(c[2], _mm256_mul_pd(t, wl.nz)));
          add(rx, ry, rz, _mm256_sub_pd(c[3], _mm256_mul_pd(u, wl.nx)), _mm256_sub_pd(c[4], _mm256_mul_pd(u, wl.ny)),
              _mm256_sub_pd(c[5], _mm256_mul_pd(u, wl.nz)), c[6], c[7], keep, lc);
        }
      }
      // Divided component by component: a Vec3 of the sums went through the stack, and reading
      // it back whole stalled store forwarding for every particle (with_own_image_forces).
      const Real sx = lane_sum(ax), sy = lane_sum(ay), sz = lane_sum(az);
      const Vec3 a_sph = walls > 0 ? Vec3(with_own_image_forces(i, near, walls, pi, mu_i, sx, sy, sz) / rhoi)
                                   : Vec3(sx / rhoi, sy / rhoi, sz / rhoi);
      p.acceleration[i] = fluid_acceleration(i, a_sph, box_walls);
    }
  }
}
template void System::uniform_fluid_forces<false>();
template void System::uniform_fluid_forces<true>();

// The moment traces of compute_pressure_corrections (fluids/pressure_correction.cpp) where
// every material takes part in pressure, four neighbours (and their mirror images) at a
// time: tr(M_i) = sum_j V_j 3c (h - r)^2 r. Lanes are summed in a fixed order.
void System::uniform_pressure_corrections() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h / scale * kImageBoundSlack;
  const Real three_c = -spiky_.gradient_coefficient;
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  correction_input_.resize(n);
  force_pressure_.resize(n);
  VolumeInput* in = correction_input_.data();
#pragma omp parallel
  {
    const auto [first, last] = thread_run();
    for (Index i = first; i < last; ++i)
      in[i] = {p.position[i].x(), p.position[i].y(), p.position[i].z(), p.mass[i] / p.density[i]};
#pragma omp barrier
    for (Index i = first; i < last; ++i) {
      const Vec3& xi = p.position[i];
      WallList near;
      const int walls = walls_near(i, near);
      const NearWalls nw(near.plane, walls, xi);
      const __m256d vxi = _mm256_set1_pd(xi.x()), vyi = _mm256_set1_pd(xi.y()), vzi = _mm256_set1_pd(xi.z());
      const __m256d vscale = _mm256_set1_pd(scale), vh = _mm256_set1_pd(h), vbound = _mm256_set1_pd(image_bound);
      const __m256d v3c = _mm256_set1_pd(three_c), vzero = _mm256_setzero_pd(), two = _mm256_set1_pd(2.0);
      __m256d acc = vzero;
      // V_j 3c (h - r)^2 r where `keep` and r < h (r in metres from the offsets in scene units;
      // the padding lanes, i itself, give r = 0 and so no term).
      auto add = [&](__m256d dx, __m256d dy, __m256d dz, __m256d volume, __m256d keep) {
        dx = _mm256_mul_pd(dx, vscale), dy = _mm256_mul_pd(dy, vscale), dz = _mm256_mul_pd(dz, vscale);
        const __m256d r =
            _mm256_sqrt_pd(_mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz)));
        const __m256d d = _mm256_sub_pd(vh, r);
        const __m256d w = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(volume, v3c), d), d), r);
        acc = _mm256_add_pd(acc, _mm256_and_pd(w, _mm256_and_pd(keep, _mm256_cmp_pd(r, vh, _CMP_LT_OQ))));
      };
      const std::uint32_t end = ends[i];
      Quad q;
      for (std::uint32_t k = offset[i]; k < end; k += 4) {
        q.at(index, k, end, i);
        __m256d c[4];  // x, y, z, V of the four
        transpose4(_mm256_load_pd(&in[q.j[0]].x), _mm256_load_pd(&in[q.j[1]].x), _mm256_load_pd(&in[q.j[2]].x),
                   _mm256_load_pd(&in[q.j[3]].x), c);
        add(_mm256_sub_pd(c[0], vxi), _mm256_sub_pd(c[1], vyi), _mm256_sub_pd(c[2], vzi), c[3], q.live);
        for (int w = 0; w < walls; ++w) {
          const WallLanes& wl = nw.lanes[w];
          const __m256d dj = wl.distance(c[0], c[1], c[2]);
          const __m256d keep =
              _mm256_and_pd(q.live, _mm256_cmp_pd(_mm256_add_pd(nw.distance_i[w], dj), vbound, _CMP_LT_OQ));
          if (_mm256_movemask_pd(keep) == 0) continue;
          const __m256d t = _mm256_mul_pd(two, dj);  // the image x_j - 2 d_j n
          add(_mm256_sub_pd(_mm256_sub_pd(c[0], _mm256_mul_pd(t, wl.nx)), vxi),
              _mm256_sub_pd(_mm256_sub_pd(c[1], _mm256_mul_pd(t, wl.ny)), vyi),
              _mm256_sub_pd(_mm256_sub_pd(c[2], _mm256_mul_pd(t, wl.nz)), vzi), c[3], keep);
        }
      }
      Real trace = lane_sum(acc);
      for (int w = 0; w < walls; ++w) {  // i's own images
        const Real r = ((near[w].mirror(xi) - xi) * scale).norm();
        if (r < h && r > 0) trace += in[i].volume * three_c * (h - r) * (h - r) * r;
      }
      force_pressure_[i] = corrected_pressure(p.pressure[i], trace);
    }
  }
}
#endif

}  // namespace sph
