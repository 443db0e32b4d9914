// The vectorised (AVX2) force pass of System in single precision (solver.fluid_precision =
// "single"): the sums of uniform_fluid_forces (fluids/system_simd.cpp), eight neighbours at
// a time in floats, each particle's total then taken on in double. It trades the last
// digits of every pair term (floats carry about 7) for less than half the work per
// neighbour. Density stays double: its pass is mostly the neighbour filter (measured no
// faster in floats), and a float density's rounding, times the stiffness, would reach the
// pressure (p = k (rho - rho_0) amplifies it about rho / (rho - rho_0) times).
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include <array>
#include <atomic>
#include <cstdint>

#include "fluids/system.h"

#include "common/neighbour_filter.h"

namespace sph {

#if defined(__AVX2__)
namespace {
// Eight rows of eight floats in, their columns out (c[k] = element k of every row).
inline void transpose8(const __m256* r, __m256* c) {
  __m256 t[8], u[8];
  for (int k = 0; k < 4; ++k) {
    t[2 * k] = _mm256_unpacklo_ps(r[2 * k], r[2 * k + 1]);      // a0 b0 a1 b1 | a4 b4 a5 b5
    t[2 * k + 1] = _mm256_unpackhi_ps(r[2 * k], r[2 * k + 1]);  // a2 b2 a3 b3 | a6 b6 a7 b7
  }
  for (int k = 0; k < 2; ++k) {
    const __m256 lo = t[4 * k], hi = t[4 * k + 1], lo2 = t[4 * k + 2], hi2 = t[4 * k + 3];
    u[4 * k] = _mm256_shuffle_ps(lo, lo2, 0x44);      // element 0 (and 4) of rows 4k .. 4k + 3
    u[4 * k + 1] = _mm256_shuffle_ps(lo, lo2, 0xEE);  // element 1 (and 5)
    u[4 * k + 2] = _mm256_shuffle_ps(hi, hi2, 0x44);  // element 2 (and 6)
    u[4 * k + 3] = _mm256_shuffle_ps(hi, hi2, 0xEE);  // element 3 (and 7)
  }
  for (int e = 0; e < 4; ++e) {
    c[e] = _mm256_permute2f128_ps(u[e], u[4 + e], 0x20);
    c[e + 4] = _mm256_permute2f128_ps(u[e], u[4 + e], 0x31);
  }
}
// The eight lanes as doubles, summed in a fixed order: ((l0 + l1) + (l2 + l3)) + ((l4 + l5) + (l6 + l7)).
inline Real lane_sum(const __m256 v) {
  alignas(32) float l[8];
  _mm256_store_ps(l, v);
  const double d[8] = {l[0], l[1], l[2], l[3], l[4], l[5], l[6], l[7]};
  return ((d[0] + d[1]) + (d[2] + d[3])) + ((d[4] + d[5]) + (d[6] + d[7]));
}
inline __m256 set1(Real x) { return _mm256_set1_ps(static_cast<float>(x)); }
// The first `live` of eight lanes set, for live = 0 .. 8.
constexpr std::array<std::array<std::int32_t, 8>, 9> make_tail_masks() {
  std::array<std::array<std::int32_t, 8>, 9> m{};
  for (int live = 0; live <= 8; ++live)
    for (int l = 0; l < 8; ++l) m[live][l] = l < live ? -1 : 0;
  return m;
}
alignas(32) constexpr std::array<std::array<std::int32_t, 8>, 9> kTailMasks = make_tail_masks();
// Eight neighbours: entries k .. k + 7 of the list, or, for a row's last 1 to 7, those with
// particle 0 in the lanes past the row's end (read, but masked off by `live`).
struct Octet {
  const Index* j;
  __m256 live;
  alignas(32) Index tail_j[8];
  void at(const Index* index, std::uint32_t k, std::uint32_t end) {
    j = index + k;
    if (k + 8 <= end) {
      live = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
      return;
    }
    const __m256i mask = _mm256_load_si256(reinterpret_cast<const __m256i*>(kTailMasks[end - k].data()));
    _mm256_store_si256(reinterpret_cast<__m256i*>(tail_j), _mm256_maskload_epi32(index + k, mask));
    live = _mm256_castsi256_ps(mask);
    j = tail_j;
  }
};
// A wall plane broadcast to eight float lanes.
struct WallLanes {
  __m256 px, py, pz, nx, ny, nz, vx, vy, vz;
  WallLanes() = default;
  explicit WallLanes(const WallPlane& w)
      : px(set1(w.point.x())), py(set1(w.point.y())), pz(set1(w.point.z())), nx(set1(w.normal.x())),
        ny(set1(w.normal.y())), nz(set1(w.normal.z())), vx(set1(w.velocity.x())), vy(set1(w.velocity.y())),
        vz(set1(w.velocity.z())) {}
  __m256 distance(__m256 x, __m256 y, __m256 z) const {
    return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_sub_ps(x, px), nx), _mm256_mul_ps(_mm256_sub_ps(y, py), ny)),
                         _mm256_mul_ps(_mm256_sub_ps(z, pz), nz));
  }
};
}  // namespace

void System::uniform_fluid_forces_single() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h / scale * kImageBoundSlack;
  const SpikyKernel spiky = spiky_;
  const ViscosityKernel viscosity = viscosity_;
  const Real mu = materials_.front().viscosity;
  const bool viscous = mu > 0;
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  const WallSet box_walls = walls_.walls_at(time_);  // (for fluid_acceleration)
  force_input_single_.resize(n);
  ForceInputSingle* in = force_input_single_.data();
  const Real* pressure = force_pressure();
  std::atomic<bool> pressure_somewhere{false};  // (as in uniform_fluid_forces)
#pragma omp parallel
  {
    const auto [first, last] = thread_run();  // (and packs their inputs)
    bool pressure_here = false;
    for (Index i = first; i < last; ++i) {
      const Vec3 &x = p.position[i], &v = p.velocity_eval[i];
      in[i] = {static_cast<float>(x.x()), static_cast<float>(x.y()),  static_cast<float>(x.z()),
               static_cast<float>(v.x()), static_cast<float>(v.y()),  static_cast<float>(v.z()),
               static_cast<float>(pressure[i]), static_cast<float>(p.mass[i] / p.density[i])};
      pressure_here = pressure_here || pressure[i] != 0;
    }
    if (pressure_here) pressure_somewhere.store(true, std::memory_order_relaxed);
#pragma omp barrier
    const bool rows_to_sum = viscous || pressure_somewhere.load(std::memory_order_relaxed);
    for (Index i = first; i < last; ++i) {
      const Vec3& xi = p.position[i];
      const Real pi = pressure[i], rhoi = p.density[i];
      WallList near;
      const int walls = walls_near(i, near);
      WallLanes wall_lanes[6];
      __m256 di[6];
      const ForceInputSingle& own = in[i];
      for (int w = 0; w < walls; ++w) {
        wall_lanes[w] = WallLanes(near[w]);
        di[w] = _mm256_set1_ps(static_cast<float>(near[w].distance(xi)));
      }
      const __m256 vxi = _mm256_set1_ps(own.x), vyi = _mm256_set1_ps(own.y), vzi = _mm256_set1_ps(own.z);
      const __m256 vvxi = _mm256_set1_ps(own.vx), vvyi = _mm256_set1_ps(own.vy), vvzi = _mm256_set1_ps(own.vz);
      const __m256 vpi = _mm256_set1_ps(own.pressure), vh = set1(h), vscale = set1(scale);
      const __m256 vbound = set1(image_bound), two = _mm256_set1_ps(2.0f);
      const __m256 vgc = set1(spiky.gradient_coefficient), vzero = _mm256_setzero_ps();
      const __m256 vlap = set1(mu * viscosity.laplacian_coefficient);
      __m256 ax = vzero, ay = vzero, az = vzero;
      // As uniform_fluid_forces' pair term, in floats: m_j / rho_j [-(p_i + p_j) grad W_spiky
      // + mu lap W_visc (v_j - v_i)] where `keep` and 0 < r < h.
      auto add = [&](__m256 rx, __m256 ry, __m256 rz, __m256 vx, __m256 vy, __m256 vz, __m256 pj, __m256 qj,
                     __m256 keep) {
        const __m256 r =
            _mm256_sqrt_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(rx, rx), _mm256_mul_ps(ry, ry)), _mm256_mul_ps(rz, rz)));
        const __m256 inside = _mm256_and_ps(
            keep, _mm256_and_ps(_mm256_cmp_ps(r, vh, _CMP_LT_OQ), _mm256_cmp_ps(r, vzero, _CMP_GT_OQ)));
        const __m256 d = _mm256_sub_ps(vh, r);
        // grad W_spiky = gf rij with gf = gc (h - r)^2 / r (gc = -3c); the lanes outside 0 < r < h
        // (r = 0 included) divide by h instead and are masked.
        const __m256 gf = _mm256_div_ps(_mm256_mul_ps(_mm256_mul_ps(vgc, d), d), _mm256_blendv_ps(vh, r, inside));
        const __m256 s = _mm256_mul_ps(_mm256_sub_ps(vzero, _mm256_add_ps(vpi, pj)), gf);
        __m256 tx = _mm256_mul_ps(s, rx), ty = _mm256_mul_ps(s, ry), tz = _mm256_mul_ps(s, rz);
        if (viscous) {
          const __m256 lap = _mm256_mul_ps(vlap, d);
          tx = _mm256_add_ps(tx, _mm256_mul_ps(lap, _mm256_sub_ps(vx, vvxi)));
          ty = _mm256_add_ps(ty, _mm256_mul_ps(lap, _mm256_sub_ps(vy, vvyi)));
          tz = _mm256_add_ps(tz, _mm256_mul_ps(lap, _mm256_sub_ps(vz, vvzi)));
        }
        // Masked after the product, as in uniform_fluid_forces: a lane past the row's end reads
        // particle 0, whose NaN (an unstable run) must not reach this particle's sum.
        ax = _mm256_add_ps(ax, _mm256_and_ps(_mm256_mul_ps(tx, qj), inside));
        ay = _mm256_add_ps(ay, _mm256_and_ps(_mm256_mul_ps(ty, qj), inside));
        az = _mm256_add_ps(az, _mm256_and_ps(_mm256_mul_ps(tz, qj), inside));
      };
      const std::uint32_t end = ends[i];
      // (Zero pressure all round: every term below is +-0, the sum stays +0.)
      const std::uint32_t begin =
          !rows_to_sum || (!viscous && pressure_free_row(pressure, pi, index, offset[i], end)) ? end : offset[i];
      Octet o;
      for (std::uint32_t k = begin; k < end; k += 8) {
        o.at(index, k, end);
        const Index* j = o.j;
        const __m256 live = o.live;
        __m256 row[8], c[8];  // c: x, y, z, vx, vy, vz, pressure, mass / density of the eight
        for (int l = 0; l < 8; ++l) row[l] = _mm256_load_ps(&in[j[l]].x);
        transpose8(row, c);
        // x_i - x_j in metres.
        add(_mm256_mul_ps(_mm256_sub_ps(vxi, c[0]), vscale), _mm256_mul_ps(_mm256_sub_ps(vyi, c[1]), vscale),
            _mm256_mul_ps(_mm256_sub_ps(vzi, c[2]), vscale), c[3], c[4], c[5], c[6], c[7], live);
        for (int w = 0; w < walls; ++w) {  // mirror images of the eight across the walls near i
          const WallLanes& wl = wall_lanes[w];
          const __m256 dj = wl.distance(c[0], c[1], c[2]);
          const __m256 keep = _mm256_and_ps(live, _mm256_cmp_ps(_mm256_add_ps(di[w], dj), vbound, _CMP_LT_OQ));
          if (_mm256_movemask_ps(keep) == 0) continue;
          const __m256 t = _mm256_mul_ps(two, dj);  // x_j - 2 d_j n; v_j - 2 ((v_j - v_wall).n) n
          const __m256 dvx = _mm256_sub_ps(c[3], wl.vx), dvy = _mm256_sub_ps(c[4], wl.vy), dvz = _mm256_sub_ps(c[5], wl.vz);
          const __m256 u = _mm256_mul_ps(
              two, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dvx, wl.nx), _mm256_mul_ps(dvy, wl.ny)), _mm256_mul_ps(dvz, wl.nz)));
          add(_mm256_mul_ps(_mm256_sub_ps(vxi, _mm256_sub_ps(c[0], _mm256_mul_ps(t, wl.nx))), vscale),
              _mm256_mul_ps(_mm256_sub_ps(vyi, _mm256_sub_ps(c[1], _mm256_mul_ps(t, wl.ny))), vscale),
              _mm256_mul_ps(_mm256_sub_ps(vzi, _mm256_sub_ps(c[2], _mm256_mul_ps(t, wl.nz))), vscale),
              _mm256_sub_ps(c[3], _mm256_mul_ps(u, wl.nx)), _mm256_sub_ps(c[4], _mm256_mul_ps(u, wl.ny)),
              _mm256_sub_ps(c[5], _mm256_mul_ps(u, wl.nz)), c[6], c[7], keep);
        }
      }
      // Divided component by component: a Vec3 of the sums went through the stack, and reading
      // it back whole stalled store forwarding for every particle (with_own_image_forces).
      const Real sx = lane_sum(ax), sy = lane_sum(ay), sz = lane_sum(az);
      // (The images in double, as uniform_fluid_forces.)
      const Vec3 a_sph = walls > 0 ? Vec3(with_own_image_forces(i, near, walls, pi, mu, sx, sy, sz) / rhoi)
                                   : Vec3(sx / rhoi, sy / rhoi, sz / rhoi);
      p.acceleration[i] = fluid_acceleration(i, a_sph, box_walls);
    }
  }
}
#endif

}  // namespace sph
