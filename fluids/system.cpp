#include "fluids/system.h"

#include <chrono>
#include <cmath>
#include <numbers>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "common/handles.h"
#include "common/leapfrog.h"

namespace sph {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

System::System(SystemSetup setup)
    : scene_(std::move(setup.scene)),
      materials_(std::move(setup.materials)),
      particles_(std::move(setup.particles)),
      handle_of_(std::move(setup.handle_of)),
      emitter_mass_(std::move(setup.emitter_mass)),
      emitter_accumulator_(scene_.emitters.size(), 0.0),
      rng_(scene_.solver.seed),
      poly6_(scene_.solver.smoothing_radius),
      spiky_(scene_.solver.smoothing_radius),
      viscosity_(scene_.solver.smoothing_radius) {
  if (handle_of_.size() != particles_.size()) handle_of_.assign(particles_.size(), -1);
  anchor_ = particles_.position;
  const Real h_scene = scene_.solver.smoothing_radius / scene_.units.sim_scale;
  skin_lists_.configure(h_scene, kSkinFraction * h_scene);
  hash_.configure(scene_.domain.min, scene_.domain.max, skin_lists_.candidate_radius());

  walls_.domain = scene_.domain;
  walls_.particle_radius = scene_.solver.particle_radius;
  walls_.sim_scale = scene_.units.sim_scale;
  colliders_.list = scene_.colliders;
  colliders_.particle_radius = scene_.solver.particle_radius;
  colliders_.sim_scale = scene_.units.sim_scale;
  colliders_.default_stiffness = scene_.domain.wall_stiffness;
  colliders_.default_damping = scene_.domain.wall_damping;

  // Model only what the scene requires: the SPH pressure passes run only when some particle
  // (present or to be emitted) takes part in pressure.
  for (auto m : particles_.material)
    if (materials_[m].takes_part_in_pressure) pressure_active_ = true;
  for (const auto& e : scene_.emitters)
    if (materials_[scene_.material_index(e.material)].takes_part_in_pressure) pressure_active_ = true;
  all_in_pressure_ = true;
  uniform_viscosity_ = true;
  for (const auto& m : materials_) {
    if (!m.takes_part_in_pressure) all_in_pressure_ = false;
    if (m.viscosity != materials_.front().viscosity) uniform_viscosity_ = false;
  }
  update_neighbourhoods(false);  // so the initial state (frame 0) has its densities and neighbours
  if (pressure_active_) compute_density_pressure();
}

// Verlet lists: the candidates (within h + skin) are rebuilt only when a particle may have
// come within h of one that is not a candidate; then, at most every kReorderEvery steps, the
// particles are renumbered in cell order first. Every step keeps the candidates within h.
void System::update_neighbourhoods(bool may_reorder) {
  if (skin_lists_.needs_rebuild(particles_.position)) {
    if (may_reorder && (last_reorder_ < 0 || steps_ - last_reorder_ >= kReorderEvery)) {
      reorder_particles();
      last_reorder_ = steps_;
    } else {
      hash_.build(particles_.position);
    }
    skin_lists_.rebuild(hash_, particles_.position);
  }
  skin_lists_.neighbours(particles_.position, neighbours_);
}

// The particles renumbered in the hash's cell order, so that neighbours are near each other
// in memory; ids, handles, anchors and extensions follow.
void System::reorder_particles() {
  hash_.build(particles_.position);
  const std::vector<Index> new_to_old = hash_.sorted_indices();
  const Index n = static_cast<Index>(new_to_old.size());
  std::vector<Index> old_to_new(n);
  for (Index k = 0; k < n; ++k) old_to_new[new_to_old[k]] = k;
  particles_.permute(new_to_old);
  std::vector<std::int32_t> handle_of(n);
  std::vector<Vec3> anchor(n);
  for (Index k = 0; k < n; ++k) {
    handle_of[k] = handle_of_[new_to_old[k]];
    anchor[k] = anchor_[new_to_old[k]];
  }
  handle_of_.swap(handle_of);
  anchor_.swap(anchor);
  hash_.renumber_to_sorted_order();
  for (auto& e : extensions_) e->on_particles_changed(old_to_new, particles_.size());
}

void System::add_extension(std::unique_ptr<Extension> extension) { extensions_.push_back(std::move(extension)); }

void System::step() {
  const auto t0 = Clock::now();
  // 1. Neighbour lists, all particles (renumbered by cell at the first step and now and then).
  if (last_reorder_ < 0) skin_lists_.invalidate();
  update_neighbourhoods(true);
  const auto t1 = Clock::now();
  times_.hash += std::chrono::duration<double>(t1 - t0).count();

  // 2. Density and pressure.
  if (pressure_active_) compute_density_pressure();
  const auto t2 = Clock::now();
  times_.density += std::chrono::duration<double>(t2 - t1).count();

  // 3. Elastic state; 4. topology (tearing).
  for (auto& e : extensions_) e->update_state(*this);
  const auto t3 = Clock::now();
  times_.state += std::chrono::duration<double>(t3 - t2).count();
  for (auto& e : extensions_) e->update_topology(*this);
  const auto t4 = Clock::now();
  times_.topology += std::chrono::duration<double>(t4 - t3).count();

  // 5. Forces.
  compute_forces();
  const auto t5 = Clock::now();
  times_.forces += std::chrono::duration<double>(t5 - t4).count();

  // 6. Leapfrog for every moving particle; handles follow their paths.
  integrate();
  time_ += dt();
  ++steps_;
  const auto t6 = Clock::now();
  times_.integrate += std::chrono::duration<double>(t6 - t5).count();

  if (!scene_.emitters.empty()) emit();
  if (!scene_.drains.empty()) drain();
  times_.emit += seconds_since(t6);
}

// Mirror boundary (scene.domain.mirror): the walls within h of particle i, so its density
// and forces also sum over the mirror images of its neighbours (and of itself). An image of
// a neighbour within h of x_i is always the image of a neighbour already in i's list (for
// particles on the domain side), so no second search is needed.
int System::walls_near(Index i, std::array<WallPlane, 6>& near) const {
  if (!scene_.domain.mirror) return 0;
  const Real h_scene = smoothing_radius() / sim_scale();
  int count = 0;
  for (const WallPlane& w : wall_planes_)
    if (w.distance(particles_.position[i]) < h_scene) near[count++] = w;
  return count;
}

void System::compute_density_pressure() {
  wall_planes_ = walls_.planes(time_);
#if defined(__AVX2__)
  if (all_in_pressure_)
    uniform_fluid_density();
  else
#endif
  if (all_in_pressure_)
    density_pressure_pass<true>();
  else
    density_pressure_pass<false>();
}

// Mirror images of neighbour j across a wall with i at distance d_i from it can be within h
// only if d_i + d_j < h (the image's offset along the normal is d_i + d_j). The bound has
// slack, so it skips only images the exact test would reject too: results are unchanged.
namespace {
constexpr Real kImageBoundSlack = 1 + 1e-9;
}

template <bool kAllInPressure>
void System::density_pressure_pass() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h2 = smoothing_radius() * smoothing_radius();
  const Real image_bound = smoothing_radius() / scale * kImageBoundSlack;
  const Real self_w = poly6_.value_r2(0);
  const Poly6Kernel poly6 = poly6_;
  const std::uint32_t* offset = neighbours_.offset.data();
  const Index* index = neighbours_.index.data();
  const Real* distance = neighbours_.distance.data();
  auto in_pressure = [&](Index j) { return kAllInPressure || materials_[p.material[j]].takes_part_in_pressure; };
#pragma omp parallel for schedule(dynamic, 256)  // each particle writes only its own slots
  for (Index i = 0; i < n; ++i) {
    const MaterialInfo& mi = materials_[p.material[i]];
    if (!kAllInPressure && !mi.takes_part_in_pressure) continue;
    // rho_i = sum_j m_j W_poly6(r_ij), self term included (FLUIDS v.2 leaves it out).
    Real rho = p.mass[i] * self_w;
    for (std::uint32_t k = offset[i]; k < offset[i + 1]; ++k) {
      const Index j = index[k];
      if (!in_pressure(j)) continue;
      const Real r = distance[k] * scale;
      rho += p.mass[j] * poly6.value_r2(r * r);
    }
    std::array<WallPlane, 6> near;
    const int walls = walls_near(i, near);
    for (int w = 0; w < walls; ++w) {
      const Vec3& xi = p.position[i];
      const Real di = near[w].distance(xi);
      const Real r2_self = (xi - near[w].mirror(xi)).squaredNorm() * scale * scale;
      if (r2_self < h2) rho += p.mass[i] * poly6.value_r2(r2_self);
      for (std::uint32_t k = offset[i]; k < offset[i + 1]; ++k) {
        const Index j = index[k];
        if (!in_pressure(j)) continue;
        if (di + near[w].distance(p.position[j]) >= image_bound) continue;
        const Real r2 = (xi - near[w].mirror(p.position[j])).squaredNorm() * scale * scale;
        if (r2 < h2) rho += p.mass[j] * poly6.value_r2(r2);
      }
    }
    p.density[i] = rho;
    Real pressure = mi.stiffness * (rho - mi.rest_density);  // FLUIDS v.2: k_int (rho - rho_0)
    if (mi.clamp_negative_pressure && pressure < 0) pressure = 0;
    p.pressure[i] = pressure;
  }
}

void System::compute_forces() {
#if defined(__AVX2__)
  if (pressure_active_ && all_in_pressure_ && uniform_viscosity_)
    uniform_fluid_forces();
  else
#endif
  if (pressure_active_ && all_in_pressure_)
    force_pass<true>();
  else
    force_pass<false>();
  ParticleSet& p = particles_;
  for (auto& e : extensions_) e->accumulate_forces(*this);
  walls_.apply(p, time_);
  colliders_.apply(p, dt());
}

template <bool kAllInPressure>
void System::force_pass() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h / scale * kImageBoundSlack;
  const Vec3 g = scene_.solver.gravity;
  const Real limit = scene_.solver.acceleration_limit;
  const auto& pg = scene_.solver.point_gravity;
  const SpikyKernel spiky = spiky_;
  const ViscosityKernel viscosity = viscosity_;
  const std::uint32_t* offset = neighbours_.offset.data();
  const Index* index = neighbours_.index.data();
  const Real* distance = neighbours_.distance.data();
  auto in_pressure = [&](Index j) { return kAllInPressure || materials_[p.material[j]].takes_part_in_pressure; };
#pragma omp parallel for schedule(dynamic, 256)  // each particle writes only its own slots
  for (Index i = 0; i < n; ++i) {
    Vec3 a_sph = Vec3::Zero();
    const MaterialInfo& mi = materials_[p.material[i]];
    if (pressure_active_ && (kAllInPressure || mi.takes_part_in_pressure)) {
      const Vec3& xi = p.position[i];
      const Vec3& vi = p.velocity_eval[i];
      const Real pi = p.pressure[i], rhoi = p.density[i];
      // a_i += m_j [-(p_i + p_j) grad W_spiky + mu lap W_visc (v_j - v_i)] / (rho_i rho_j)
      // (Muller 2003 eqs. 10 and 14; mu is the pair's mean). Muller and FLUIDS v.2 halve the
      // pressure term, which makes a linear pressure field push with half its gradient (a
      // column then needs twice rho g d to stand); without the 1/2 the sum gives grad p / rho.
      // r is the pair's distance in metres, rij = (x_i - x_j) in metres.
      auto add_pair = [&](Index j, const Vec3& rij, Real r, const Vec3& vj) {
        Vec3 term = (-(pi + p.pressure[j])) * spiky.gradient(rij, r);
        // One viscosity for every material: the pair's mean is that value (same bits).
        const Real mu = uniform_viscosity_ ? 0.5 * (mi.viscosity + mi.viscosity)
                                           : 0.5 * (mi.viscosity + materials_[p.material[j]].viscosity);
        if (mu > 0) term += (mu * viscosity.laplacian(r)) * (vj - vi);
        a_sph += term * (p.mass[j] / (rhoi * p.density[j]));
      };
      // Ordinary neighbours: the list has their distance already.
      for (std::uint32_t k = offset[i]; k < offset[i + 1]; ++k) {
        const Index j = index[k];
        if (!in_pressure(j)) continue;
        const Real r = distance[k] * scale;
        if (r >= h) continue;
        add_pair(j, (xi - p.position[j]) * scale, r, p.velocity_eval[j]);
      }
      // Mirror images (of i itself and of its neighbours) across the walls within h.
      auto add_image = [&](Index j, const Vec3& xj, const Vec3& vj) {
        const Vec3 rij = (xi - xj) * scale;
        const Real r = rij.norm();
        if (r >= h) return;
        add_pair(j, rij, r, vj);
      };
      std::array<WallPlane, 6> near;
      const int walls = walls_near(i, near);
      for (int w = 0; w < walls; ++w) {
        const Real di = near[w].distance(xi);
        add_image(i, near[w].mirror(xi), near[w].mirror_velocity(vi));
        for (std::uint32_t k = offset[i]; k < offset[i + 1]; ++k) {
          const Index j = index[k];
          if (!in_pressure(j)) continue;
          if (di + near[w].distance(p.position[j]) >= image_bound) continue;
          add_image(j, near[w].mirror(p.position[j]), near[w].mirror_velocity(p.velocity_eval[j]));
        }
      }
      // The FLUIDS "speed limit" caps this SPH acceleration, not the velocity.
      if (limit > 0) {
        const Real len = a_sph.norm();
        if (len > limit) a_sph *= limit / len;
      }
    }
    Vec3 a = a_sph + g;
    if (pg) {
      const Vec3 d = pg->center - p.position[i];
      const Real len = d.norm();
      if (len > 0) a += (pg->strength / len) * d;
    }
    p.acceleration[i] = a;
  }
}

#if defined(__AVX2__)
namespace {
// Four rows of four doubles in, their columns out (c[k] = lane k of every row).
inline void transpose4(const __m256d r0, const __m256d r1, const __m256d r2, const __m256d r3, __m256d* c) {
  const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
  c[0] = _mm256_permute2f128_pd(t0, t2, 0x20);
  c[1] = _mm256_permute2f128_pd(t1, t3, 0x20);
  c[2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  c[3] = _mm256_permute2f128_pd(t1, t3, 0x31);
}
// (l0 + l1) + (l2 + l3): a fixed order.
inline Real lane_sum(const __m256d v) {
  alignas(32) double l[4];
  _mm256_store_pd(l, v);
  return (l[0] + l[1]) + (l[2] + l[3]);
}
// A wall plane broadcast to four lanes.
struct WallLanes {
  __m256d px, py, pz, nx, ny, nz, vx, vy, vz;
  WallLanes() = default;
  explicit WallLanes(const WallPlane& w)
      : px(_mm256_set1_pd(w.point.x())), py(_mm256_set1_pd(w.point.y())), pz(_mm256_set1_pd(w.point.z())),
        nx(_mm256_set1_pd(w.normal.x())), ny(_mm256_set1_pd(w.normal.y())), nz(_mm256_set1_pd(w.normal.z())),
        vx(_mm256_set1_pd(w.velocity.x())), vy(_mm256_set1_pd(w.velocity.y())), vz(_mm256_set1_pd(w.velocity.z())) {}
  // (x - point).normal, summed ((x n_x + y n_y) + z n_z).
  __m256d distance(__m256d x, __m256d y, __m256d z) const {
    return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(x, px), nx), _mm256_mul_pd(_mm256_sub_pd(y, py), ny)),
                         _mm256_mul_pd(_mm256_sub_pd(z, pz), nz));
  }
};
// Four neighbours: entries k .. k + 3 of the list, or, for a row's last 1 to 3, copies
// padded with particle i at distance `pad`; `live` masks the lanes that are entries.
struct Quad {
  const Index* j;
  const Real* r;
  __m256d live;
  alignas(32) Index tail_j[4];
  alignas(32) double tail_r[4];
  void at(const Index* index, const Real* distance, std::uint32_t k, std::uint32_t end, Index i, Real pad) {
    j = index + k;
    r = distance + k;
    if (k + 4 <= end) {
      live = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
      return;
    }
    alignas(32) std::int64_t mask[4];
    for (std::uint32_t l = 0; l < 4; ++l) {
      mask[l] = k + l < end ? -1 : 0;
      tail_j[l] = k + l < end ? index[k + l] : i;
      tail_r[l] = k + l < end ? distance[k + l] : pad;
    }
    live = _mm256_castsi256_pd(_mm256_load_si256(reinterpret_cast<const __m256i*>(mask)));
    j = tail_j;
    r = tail_r;
  }
};
}  // namespace

// density_pressure_pass<true>, four neighbours at a time (AVX2):
// rho_i = m_i W(0) + sum_j m_j W_poly6(r_ij) + the mirror images (Muller 2003 eq. 3 with
// eq. 20). Lanes are summed in a fixed order: the result depends on the neighbour order
// only, not on the threads.
void System::uniform_fluid_density() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius(), h2 = h * h;
  const Real image_bound = h / scale * kImageBoundSlack;
  const Real self_w = poly6_.value_r2(0);
  const Poly6Kernel poly6 = poly6_;
  const std::uint32_t* offset = neighbours_.offset.data();
  const Index* index = neighbours_.index.data();
  const Real* distance = neighbours_.distance.data();
  density_input_.resize(n);
  DensityInput* in = density_input_.data();
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (Index i = 0; i < n; ++i) in[i] = {p.position[i].x(), p.position[i].y(), p.position[i].z(), p.mass[i]};
#pragma omp for schedule(dynamic, 256)  // each particle writes only its own slots
    for (Index i = 0; i < n; ++i) {
      const Vec3& xi = p.position[i];
      std::array<WallPlane, 6> near;
      const int walls = walls_near(i, near);
      WallLanes wall_lanes[6];
      __m256d di[6];
      for (int w = 0; w < walls; ++w) {
        wall_lanes[w] = WallLanes(near[w]);
        di[w] = _mm256_set1_pd(near[w].distance(xi));
      }
      const __m256d vxi = _mm256_set1_pd(xi.x()), vyi = _mm256_set1_pd(xi.y()), vzi = _mm256_set1_pd(xi.z());
      const __m256d vscale = _mm256_set1_pd(scale), vh2 = _mm256_set1_pd(h2), vbound = _mm256_set1_pd(image_bound);
      const __m256d vc = _mm256_set1_pd(poly6.coefficient), two = _mm256_set1_pd(2.0);
      __m256d acc = _mm256_setzero_pd();
      // m_j W_poly6(r^2) = m_j c (h^2 - r^2)^3 where r^2 < h^2, else 0.
      auto add = [&](__m256d r2, __m256d m, __m256d keep) {
        const __m256d d = _mm256_sub_pd(vh2, r2);
        const __m256d w = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(vc, d), d), d);
        acc = _mm256_add_pd(acc, _mm256_and_pd(_mm256_mul_pd(m, w), _mm256_and_pd(keep, _mm256_cmp_pd(r2, vh2, _CMP_LT_OQ))));
      };
      const std::uint32_t end = offset[i + 1];
      Quad q;
      for (std::uint32_t k = offset[i]; k < end; k += 4) {
        q.at(index, distance, k, end, i, 2 * h / scale);
        __m256d c[4];  // x, y, z, m of the four
        transpose4(_mm256_load_pd(&in[q.j[0]].x), _mm256_load_pd(&in[q.j[1]].x), _mm256_load_pd(&in[q.j[2]].x),
                   _mm256_load_pd(&in[q.j[3]].x), c);
        const __m256d r = _mm256_mul_pd(_mm256_loadu_pd(q.r), vscale);
        add(_mm256_mul_pd(r, r), c[3], q.live);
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
    }
  }
}

// force_pass<true> for the common case (every material in pressure, one viscosity), four
// neighbours (and their mirror images) at a time (AVX2), with 1 / rho_i out of the sum:
// a_i = 1/rho_i sum_j (m_j / rho_j) [-(p_i + p_j) grad W_spiky + mu lap W_visc (v_j - v_i)]
// (Muller 2003 eqs. 10 and 14, without the 1/2 as in force_pass). Lanes are summed in a
// fixed order: the result depends on the neighbour order only, not on the threads.
void System::uniform_fluid_forces() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h / scale * kImageBoundSlack;
  const Vec3 g = scene_.solver.gravity;
  const Real limit = scene_.solver.acceleration_limit;
  const auto& pg = scene_.solver.point_gravity;
  const SpikyKernel spiky = spiky_;
  const ViscosityKernel viscosity = viscosity_;
  const Real mu = 0.5 * (materials_.front().viscosity + materials_.front().viscosity);
  const bool viscous = mu > 0;
  const std::uint32_t* offset = neighbours_.offset.data();
  const Index* index = neighbours_.index.data();
  const Real* distance = neighbours_.distance.data();
  force_input_.resize(n);
  ForceInput* in = force_input_.data();
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (Index i = 0; i < n; ++i)
      in[i] = {p.position[i].x(), p.position[i].y(), p.position[i].z(), p.velocity_eval[i].x(),
               p.velocity_eval[i].y(), p.velocity_eval[i].z(), p.pressure[i], p.mass[i] / p.density[i]};
#pragma omp for schedule(dynamic, 256)  // each particle writes only its own slots
    for (Index i = 0; i < n; ++i) {
      const Vec3& xi = p.position[i];
      const Vec3& vi = p.velocity_eval[i];
      const Real pi = p.pressure[i], rhoi = p.density[i];
      std::array<WallPlane, 6> near;
      const int walls = walls_near(i, near);
      WallLanes wall_lanes[6];
      __m256d di[6];
      for (int w = 0; w < walls; ++w) {
        wall_lanes[w] = WallLanes(near[w]);
        di[w] = _mm256_set1_pd(near[w].distance(xi));
      }
      const __m256d vxi = _mm256_set1_pd(xi.x()), vyi = _mm256_set1_pd(xi.y()), vzi = _mm256_set1_pd(xi.z());
      const __m256d vvxi = _mm256_set1_pd(vi.x()), vvyi = _mm256_set1_pd(vi.y()), vvzi = _mm256_set1_pd(vi.z());
      const __m256d vpi = _mm256_set1_pd(pi), vh = _mm256_set1_pd(h), vscale = _mm256_set1_pd(scale);
      const __m256d vbound = _mm256_set1_pd(image_bound), two = _mm256_set1_pd(2.0);
      const __m256d vgc = _mm256_set1_pd(spiky.gradient_coefficient), vzero = _mm256_setzero_pd();
      const __m256d vmu = _mm256_set1_pd(mu), vlc = _mm256_set1_pd(viscosity.laplacian_coefficient);
      const __m256d sign = _mm256_set1_pd(-0.0);
      __m256d ax = vzero, ay = vzero, az = vzero;
      // One pair term per lane, times m_j / rho_j, where `keep` and r < h (r in metres, rij
      // = x_i - x_j in metres): grad W_spiky = (-3 c (h - r)^2 / r) rij, zero at r = 0 as in
      // SpikyKernel::gradient; lap W_visc = 45 / (pi h^6) (h - r).
      auto add = [&](__m256d rx, __m256d ry, __m256d rz, __m256d r, __m256d vx, __m256d vy, __m256d vz,
                     __m256d pj, __m256d qj, __m256d keep) {
        const __m256d inside = _mm256_and_pd(keep, _mm256_cmp_pd(r, vh, _CMP_LT_OQ));
        const __m256d positive = _mm256_cmp_pd(r, vzero, _CMP_GT_OQ);
        const __m256d d = _mm256_sub_pd(vh, r);
        const __m256d gf = _mm256_and_pd(
            _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(vgc, d), d), _mm256_blendv_pd(vh, r, positive)), positive);
        const __m256d s = _mm256_xor_pd(_mm256_add_pd(vpi, pj), sign);  // -(p_i + p_j)
        __m256d tx = _mm256_mul_pd(s, _mm256_mul_pd(gf, rx));
        __m256d ty = _mm256_mul_pd(s, _mm256_mul_pd(gf, ry));
        __m256d tz = _mm256_mul_pd(s, _mm256_mul_pd(gf, rz));
        if (viscous) {
          const __m256d lap = _mm256_mul_pd(vmu, _mm256_mul_pd(vlc, d));
          tx = _mm256_add_pd(tx, _mm256_mul_pd(lap, _mm256_sub_pd(vx, vvxi)));
          ty = _mm256_add_pd(ty, _mm256_mul_pd(lap, _mm256_sub_pd(vy, vvyi)));
          tz = _mm256_add_pd(tz, _mm256_mul_pd(lap, _mm256_sub_pd(vz, vvzi)));
        }
        ax = _mm256_add_pd(ax, _mm256_and_pd(_mm256_mul_pd(tx, qj), inside));
        ay = _mm256_add_pd(ay, _mm256_and_pd(_mm256_mul_pd(ty, qj), inside));
        az = _mm256_add_pd(az, _mm256_and_pd(_mm256_mul_pd(tz, qj), inside));
      };
      const std::uint32_t end = offset[i + 1];
      Quad q;
      for (std::uint32_t k = offset[i]; k < end; k += 4) {
        q.at(index, distance, k, end, i, 2 * h / scale);
        __m256d c[8];  // x, y, z, vx, vy, vz, pressure, mass / density of the four
        transpose4(_mm256_load_pd(&in[q.j[0]].x), _mm256_load_pd(&in[q.j[1]].x), _mm256_load_pd(&in[q.j[2]].x),
                   _mm256_load_pd(&in[q.j[3]].x), c);
        transpose4(_mm256_load_pd(&in[q.j[0]].vy), _mm256_load_pd(&in[q.j[1]].vy), _mm256_load_pd(&in[q.j[2]].vy),
                   _mm256_load_pd(&in[q.j[3]].vy), c + 4);
        const __m256d r = _mm256_mul_pd(_mm256_loadu_pd(q.r), vscale);
        add(_mm256_mul_pd(_mm256_sub_pd(vxi, c[0]), vscale), _mm256_mul_pd(_mm256_sub_pd(vyi, c[1]), vscale),
            _mm256_mul_pd(_mm256_sub_pd(vzi, c[2]), vscale), r, c[3], c[4], c[5], c[6], c[7], q.live);
        for (int w = 0; w < walls; ++w) {  // mirror images of the four across the walls near i
          const WallLanes& wl = wall_lanes[w];
          const __m256d dj = wl.distance(c[0], c[1], c[2]);
          const __m256d keep = _mm256_and_pd(q.live, _mm256_cmp_pd(_mm256_add_pd(di[w], dj), vbound, _CMP_LT_OQ));
          if (_mm256_movemask_pd(keep) == 0) continue;
          // x_j - 2 d_j n; v_j - 2 ((v_j - v_wall).n) n (free slip).
          const __m256d t = _mm256_mul_pd(two, dj);
          const __m256d rx = _mm256_mul_pd(_mm256_sub_pd(vxi, _mm256_sub_pd(c[0], _mm256_mul_pd(t, wl.nx))), vscale);
          const __m256d ry = _mm256_mul_pd(_mm256_sub_pd(vyi, _mm256_sub_pd(c[1], _mm256_mul_pd(t, wl.ny))), vscale);
          const __m256d rz = _mm256_mul_pd(_mm256_sub_pd(vzi, _mm256_sub_pd(c[2], _mm256_mul_pd(t, wl.nz))), vscale);
          const __m256d r_image = _mm256_sqrt_pd(
              _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(rx, rx), _mm256_mul_pd(ry, ry)), _mm256_mul_pd(rz, rz)));
          const __m256d dvx = _mm256_sub_pd(c[3], wl.vx), dvy = _mm256_sub_pd(c[4], wl.vy), dvz = _mm256_sub_pd(c[5], wl.vz);
          const __m256d u = _mm256_mul_pd(two, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dvx, wl.nx), _mm256_mul_pd(dvy, wl.ny)),
                                                            _mm256_mul_pd(dvz, wl.nz)));
          add(rx, ry, rz, r_image, _mm256_sub_pd(c[3], _mm256_mul_pd(u, wl.nx)), _mm256_sub_pd(c[4], _mm256_mul_pd(u, wl.ny)),
              _mm256_sub_pd(c[5], _mm256_mul_pd(u, wl.nz)), c[6], c[7], keep);
        }
      }
      Vec3 sum(lane_sum(ax), lane_sum(ay), lane_sum(az));
      for (int w = 0; w < walls; ++w) {  // i's own images
        const Vec3 rij = (xi - near[w].mirror(xi)) * scale;
        const Real r = rij.norm();
        if (r >= h) continue;
        Vec3 term = (-(pi + pi)) * spiky.gradient(rij, r);
        if (viscous) term += (mu * viscosity.laplacian(r)) * (near[w].mirror_velocity(vi) - vi);
        sum += term * in[i].mass_over_density;
      }
      Vec3 a_sph = sum / rhoi;
      if (limit > 0) {  // the FLUIDS "speed limit" caps the SPH acceleration
        const Real len = a_sph.norm();
        if (len > limit) a_sph *= limit / len;
      }
      Vec3 a = a_sph + g;
      if (pg) {
        const Vec3 dd = pg->center - p.position[i];
        const Real len = dd.norm();
        if (len > 0) a += (pg->strength / len) * dd;
      }
      p.acceleration[i] = a;
    }
  }
}
#endif

void System::integrate() {
  leapfrog_advance(particles_, dt(), sim_scale());
  // Handles and fixed particles: positions prescribed, velocity that of the path.
  const Real t_next = time_ + dt();
  const Index n = static_cast<Index>(particles_.size());
  for (Index i = 0; i < n; ++i) {
    if (particles_.flags[i] & kFixed) {
      particles_.velocity[i].setZero();
      particles_.velocity_eval[i].setZero();
    } else if (handle_of_[i] >= 0) {
      const auto& path = scene_.handles[handle_of_[i]].path;
      particles_.position[i] = anchor_[i] + path_offset(path, t_next);
      const Vec3 v = path_velocity(path, t_next) * sim_scale();
      particles_.velocity[i] = v;
      particles_.velocity_eval[i] = v;
    }
  }
}

void System::emit() {
  const std::size_t before = particles_.size();
  for (std::size_t e = 0; e < scene_.emitters.size(); ++e) {
    const EmitterDesc& em = scene_.emitters[e];
    if (time_ < em.start || (em.stop && time_ > *em.stop)) continue;
    emitter_accumulator_[e] += em.rate * dt();
    const int count = static_cast<int>(std::floor(emitter_accumulator_[e]));
    emitter_accumulator_[e] -= count;
    const Vec3 dir = em.direction.normalized();
    // Orthonormal basis (u, w) across the direction.
    const Vec3 helper = std::abs(dir.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = dir.cross(helper).normalized(), w = dir.cross(u);
    const Real radius = em.radius > 0 ? em.radius : em.spacing;
    const Real cos_spread = std::cos(em.spread * std::numbers::pi / 180);
    const int mat = scene_.material_index(em.material);
    for (int k = 0; k < count; ++k) {
      // Direction uniform on the spherical cap of half-angle `spread`.
      const Real cz = 1 - rng_.uniform() * (1 - cos_spread), phi = 2 * std::numbers::pi * rng_.uniform();
      const Real sz = std::sqrt(std::max(Real(0), 1 - cz * cz));
      const Vec3 d = cz * dir + sz * (std::cos(phi) * u + std::sin(phi) * w);
      // Start point uniform on the emission disk, staggered along the stream by the
      // fraction of the step at which it left, so one step's particles never coincide.
      const Real rr = radius * std::sqrt(rng_.uniform()), ang = 2 * std::numbers::pi * rng_.uniform();
      const Real travelled = em.speed * dt() * (Real(k) / count) / sim_scale();
      const Vec3 x = em.position + rr * (std::cos(ang) * u + std::sin(ang) * w) + travelled * d;
      particles_.add(x, em.speed * d, emitter_mass_[e], mat);
      handle_of_.push_back(-1);
      anchor_.push_back(x);
      ++emitted_;
    }
  }
  if (particles_.size() != before) skin_lists_.invalidate();
  if (particles_.size() != before && !extensions_.empty()) {
    std::vector<Index> identity(before);
    for (std::size_t i = 0; i < before; ++i) identity[i] = static_cast<Index>(i);
    for (auto& ext : extensions_) ext->on_particles_changed(identity, particles_.size());
  }
}

void System::drain() {
  const std::size_t n = particles_.size();
  std::vector<std::uint8_t> keep(n, 1);
  bool any = false;
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& d : scene_.drains)
      if (d.shape.contains(particles_.position[i])) {
        keep[i] = 0;
        any = true;
        break;
      }
  if (!any) return;
  const auto old_to_new = particles_.compact(keep);
  particles_changed(old_to_new);
}

void System::particles_changed(const std::vector<Index>& old_to_new) {
  skin_lists_.invalidate();
  std::size_t w = 0;
  for (std::size_t r = 0; r < old_to_new.size(); ++r) {
    if (old_to_new[r] < 0) {
      ++drained_;
      continue;
    }
    handle_of_[w] = handle_of_[r];
    anchor_[w] = anchor_[r];
    ++w;
  }
  handle_of_.resize(w);
  anchor_.resize(w);
  for (auto& e : extensions_) e->on_particles_changed(old_to_new, particles_.size());
}

}  // namespace sph
