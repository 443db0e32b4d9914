// Stored neighbour rows or a walk of the hash's cells? The density sum of the 64k dam break
// (sph bench's dam_break/64k after 60 steps, the column collapsing), timed both ways, at 1 and
// 2 threads (docs/performance.md, "Neighbour lists or a walk of the cells"):
//   stored_rows: rows of the neighbours within h, built once before the timing (as the
//                step's lists are kept between rebuilds), the neighbours' positions gathered
//                four at a time;
//   cell_walk:   no lists: each pass builds the hash (cells of h / 2), packs the positions
//                in its order and walks, for each particle, the rows of cells within h
//                (SpatialHash::candidate_rows_within), four consecutive candidates at a time.
// Both sum rho_i = m sum_j W_poly6(r_ij) (Muller 2003 eq. 3, the self term included, no
// walls) with the same arithmetic; the two densities must agree to 1e-12. The question is
// issue 7's 200 bytes per fluid particle, which leaves no room for stored rows: what would
// walking the cells in every pass cost instead?
#if defined(__AVX2__)
#include <benchmark/benchmark.h>
#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cases.h"
#include "common/kernels.h"
#include "common/simd.h"
#include "common/spatial_hash.h"
#include "runner/bench_cases.h"
#include "runner/build.h"

namespace sph_bench {
namespace {

using sph::Index;
using sph::Real;

using sph::simd::first_lanes;
using sph::simd::lane_sum;

// The poly6 sum of particle i at (xi, yi, zi) over four candidates (x y z 0 rows), the lanes
// of `live` only; positions in scene units, r^2 scaled to metres.
struct Poly6Sum {
  __m256d c, h2, scale2, mass, acc = _mm256_setzero_pd();
  __m256d xi, yi, zi;
  void add(__m256d row0, __m256d row1, __m256d row2, __m256d row3, __m256d live) {
    __m256d col[4];
    sph::simd::transpose4(row0, row1, row2, row3, col);
    const __m256d dx = _mm256_sub_pd(xi, col[0]), dy = _mm256_sub_pd(yi, col[1]), dz = _mm256_sub_pd(zi, col[2]);
    const __m256d r2 = _mm256_mul_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz)), scale2);
    const __m256d keep = _mm256_and_pd(live, _mm256_cmp_pd(r2, h2, _CMP_LT_OQ));
    const __m256d d = _mm256_sub_pd(h2, r2);
    const __m256d w = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(c, d), d), d);
    acc = _mm256_add_pd(acc, _mm256_and_pd(_mm256_mul_pd(mass, w), keep));
  }
};

struct Setup {
  std::unique_ptr<sph::System> system;
  Real h_scene = 0;  // h in scene units
  sph::SpatialHash hash;
  sph::NeighbourList rows;  // within h, i excluded
};

Setup& setup() {
  static Setup s = [] {
    Setup out;
    const sph::bench::BenchCase* c = nullptr;
    for (const auto& b : sph::bench::bench_cases())
      if (b.name == "dam_break/64k") c = &b;
    if (!c) throw std::logic_error("sph bench has no case dam_break/64k");
    out.system = sph::build_system(sph::bench::load_case_scene(*c, SPH_SOURCE_DIR));
    for (int k = 0; k < 60; ++k) out.system->step();
    out.h_scene = out.system->smoothing_radius() / out.system->sim_scale();
    const sph::Scene& scene = out.system->scene();
    out.hash.configure(scene.domain.min, scene.domain.max, out.h_scene / 2);
    out.hash.build(out.system->particles().position);
    sph::build_neighbour_list(out.hash, out.system->particles().position, out.h_scene, out.rows, false);
    return out;
  }();
  return s;
}

void BM_DensitySum(benchmark::State& state, bool walk, int threads) {
  omp_set_num_threads(threads);
  Setup& s = setup();
  const sph::ParticleSet& p = s.system->particles();
  const Index n = static_cast<Index>(p.size());
  const Real h = s.system->smoothing_radius(), scale = s.system->sim_scale();
  const sph::Poly6Kernel poly6(h);
  if (std::any_of(p.mass.begin(), p.mass.end(), [&](Real m) { return m != p.mass[0]; })) {
    state.SkipWithError("the sums take one mass for every particle");
    return;
  }
  // x y z 0 per particle, 32-byte aligned; in particle order (stored_rows) or the hash's (cell_walk).
  std::vector<Real> storage(4 * static_cast<std::size_t>(n) + 20);
  Real* packed = storage.data() + (4 - (reinterpret_cast<std::uintptr_t>(storage.data()) / sizeof(Real)) % 4) % 4;
  std::vector<Real> rho(n), rho_other(n);
  sph::SpatialHash hash = s.hash;
  long candidates = 0;
  const auto pass = [&](std::vector<Real>& out) {
    Poly6Sum base{_mm256_set1_pd(poly6.coefficient), _mm256_set1_pd(h * h), _mm256_set1_pd(scale * scale),
                  _mm256_set1_pd(p.mass[0])};
    long tested = 0;
    if (walk) {
      hash.build(p.position);
      const std::vector<Index>& sorted = hash.sorted_indices();
#pragma omp parallel for schedule(static)
      for (Index k = 0; k < n; ++k) _mm256_store_pd(packed + 4 * k, _mm256_setr_pd(p.position[sorted[k]].x(),
                                                      p.position[sorted[k]].y(), p.position[sorted[k]].z(), 0));
#pragma omp parallel for schedule(static) reduction(+ : tested)
      for (Index k = 0; k < n; ++k) {
        const Real* own = packed + 4 * k;
        sph::SpatialHash::CandidateRows cells;
        const int count = hash.candidate_rows_within(sph::Vec3(own[0], own[1], own[2]), s.h_scene, cells);
        Poly6Sum sum = base;
        sum.xi = _mm256_set1_pd(own[0]), sum.yi = _mm256_set1_pd(own[1]), sum.zi = _mm256_set1_pd(own[2]);
        for (int r = 0; r < count; ++r) {
          const int begin = cells[r][0], end = cells[r][1];
          tested += end - begin;
          for (int j = begin; j < end; j += 4)  // (past the row: masked; the padding holds the reads)
            sum.add(_mm256_load_pd(packed + 4 * j), _mm256_load_pd(packed + 4 * j + 4), _mm256_load_pd(packed + 4 * j + 8),
                    _mm256_load_pd(packed + 4 * j + 12), first_lanes(end - j));
        }
        out[sorted[k]] = lane_sum(sum.acc);  // (its own r = 0 among the candidates: the self term)
      }
    } else {
#pragma omp parallel for schedule(static)
      for (Index i = 0; i < n; ++i)
        _mm256_store_pd(packed + 4 * i, _mm256_setr_pd(p.position[i].x(), p.position[i].y(), p.position[i].z(), 0));
      const std::uint32_t* ends = s.rows.ends();
      const Index* index = s.rows.index.data();
#pragma omp parallel for schedule(static) reduction(+ : tested)
      for (Index i = 0; i < n; ++i) {
        Poly6Sum sum = base;
        sum.xi = _mm256_set1_pd(packed[4 * i]), sum.yi = _mm256_set1_pd(packed[4 * i + 1]);
        sum.zi = _mm256_set1_pd(packed[4 * i + 2]);
        const std::uint32_t begin = s.rows.offset[i], end = ends[i];
        tested += end - begin;
        for (std::uint32_t k = begin; k < end; k += 4) {
          Index j[4];
          for (std::uint32_t l = 0; l < 4; ++l) j[l] = k + l < end ? index[k + l] : i;
          sum.add(_mm256_load_pd(packed + 4 * j[0]), _mm256_load_pd(packed + 4 * j[1]), _mm256_load_pd(packed + 4 * j[2]),
                  _mm256_load_pd(packed + 4 * j[3]), first_lanes(static_cast<std::int64_t>(end) - k));
        }
        out[i] = lane_sum(sum.acc) + p.mass[0] * poly6.value_r2(0);
      }
    }
    candidates = tested;
  };
  for (auto _ : state) {
    pass(rho);
    benchmark::DoNotOptimize(rho.data());
  }
  // The other way once, untimed: the same densities, to rounding.
  walk = !walk;
  pass(rho_other);
  walk = !walk;
  pass(rho);  // (candidates as this case counts them)
  Real worst = 0;
  for (Index i = 0; i < n; ++i) worst = std::max(worst, std::abs(rho[i] - rho_other[i]) / rho_other[i]);
  if (!(worst < 1e-12)) {
    state.SkipWithError(("the two sums differ by " + std::to_string(worst) + " (relative)").c_str());
    return;
  }
  state.counters["particles"] = static_cast<double>(n);
  state.counters["threads"] = threads;
  state.counters["candidates_per_particle"] = static_cast<double>(candidates) / static_cast<double>(n);
  state.counters["neighbours_per_particle"] = static_cast<double>(s.rows.entries()) / static_cast<double>(n);
  // What each keeps between passes, per particle, beside the packed positions that both read:
  // the rows (4-byte indices and the offsets), or the hash (cell starts, sorted indices).
  const sph::MemoryUsage held = [&] {
    sph::MemoryUsage m;
    if (walk) {
      hash.add_memory_usage("hash", m);
    } else {
      s.rows.add_memory_usage("rows", m);
    }
    return m;
  }();
  state.counters["held_bytes_per_particle"] = static_cast<double>(held.total()) / static_cast<double>(n);
}

}  // namespace

void register_neighbour_walk_cases() {
  for (bool walk : {false, true})
    for (int threads : {1, 2})
      benchmark::RegisterBenchmark(
          (std::string("density_sum/dam_break_64k/") + (walk ? "cell_walk" : "stored_rows") + "/threads:" +
           std::to_string(threads)).c_str(),
          [walk, threads](benchmark::State& st) { BM_DensitySum(st, walk, threads); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
}

}  // namespace sph_bench
#else
namespace sph_bench {
void register_neighbour_walk_cases() {}  // (the sums are AVX2 code)
}  // namespace sph_bench
#endif
