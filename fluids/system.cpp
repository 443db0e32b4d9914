#include "fluids/system.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "common/handles.h"
#include "common/leapfrog.h"
#include "common/neighbour_filter.h"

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
  if (!scene_.handles.empty()) anchor_ = particles_.position;  // (only handles read anchors)
  const Real h_scene = scene_.solver.smoothing_radius / scene_.units.sim_scale;
  skin_lists_.configure(h_scene, kSkinFraction * h_scene);
  // Cells of half the candidate radius, where that grid stays small (at most 8 cells a
  // particle, or 2^20): a rebuild then tests the 5 x 5 x 5 cells around each particle, 58% of
  // the volume of 3 x 3 x 3 cells of the whole radius (docs/performance.md).
  const Real candidate_radius = skin_lists_.candidate_radius();
  const double half_cells = SpatialHash::cell_count(scene_.domain.min, scene_.domain.max, candidate_radius / 2);
  const bool half = half_cells <= std::max(8.0 * static_cast<double>(particles_.size()), double(1 << 20));
  hash_.configure(scene_.domain.min, scene_.domain.max, half ? candidate_radius / 2 : candidate_radius);

  walls_.domain = scene_.domain;
  walls_.particle_radius = scene_.solver.particle_radius;
  walls_.sim_scale = scene_.units.sim_scale;
  colliders_.list = scene_.colliders;
  colliders_.particle_radius = scene_.solver.particle_radius;
  colliders_.sim_scale = scene_.units.sim_scale;
  colliders_.default_stiffness = scene_.domain.wall_stiffness;
  colliders_.default_damping = scene_.domain.wall_damping;
  for (const MaterialInfo& m : materials_) colliders_.material_is_solid.push_back(!m.is_fluid);

  // Model only what the scene requires: the SPH pressure passes run only when some particle
  // (present or to be emitted) takes part in pressure.
  for (auto m : particles_.material)
    if (materials_[m].takes_part_in_pressure) pressure_active_ = true;
  for (const auto& e : scene_.emitters)
    if (materials_[scene_.material_index(e.material)].takes_part_in_pressure) pressure_active_ = true;
  // Number density (Solenthaler and Pajarola 2008) where particles of different rest
  // densities meet in the pressure sum, or solids take part in it: rho_i = m_i sum_j W_ij.
  // The mass-weighted sum would give a light particle next to heavy ones a false density.
  std::vector<bool>& present = material_present_;
  present.assign(materials_.size(), false);
  for (auto m : particles_.material) present[m] = true;
  for (const auto& e : scene_.emitters) present[scene_.material_index(e.material)] = true;
  Real pressure_rest_density = -1;
  for (std::size_t m = 0; m < materials_.size(); ++m) {
    if (!present[m] || !materials_[m].takes_part_in_pressure) continue;
    if (!materials_[m].is_fluid) number_density_ = true;
    if (pressure_rest_density < 0) pressure_rest_density = materials_[m].rest_density;
    else if (materials_[m].rest_density != pressure_rest_density) number_density_ = true;
  }
  all_in_pressure_ = true;
  uniform_viscosity_ = true;
  for (const auto& m : materials_) {
    if (!m.takes_part_in_pressure) all_in_pressure_ = false;
    if (m.viscosity != materials_.front().viscosity) uniform_viscosity_ = false;
  }
  dt_ = dt_prev_ = allowed_dt_ = scene_.solver.dt;
  for (const auto& m : materials_) {
    limit_names_.sound_speed.push_back("sound speed of " + m.name);
    limit_names_.viscosity.push_back("viscosity of " + m.name);
  }
  for (const auto& c : scene_.colliders) limit_names_.collider.push_back("collider " + c.name);
  // The initial state (frame 0) with its densities and neighbours. A scene without SPH
  // pressure builds no lists here: unless an extension reads them (then every step builds
  // them), they would be held, never used, for the whole run.
  if (pressure_active_) {
    update_neighbourhoods(false);
    compute_density_pressure();
  }
}

// Verlet lists: the candidates (within h + skin) are rebuilt only when a particle may have
// come within h of one that is not a candidate; then, at most every kReorderEvery steps, the
// particles are renumbered in cell order first. Every step keeps the candidates within h.
void System::update_neighbourhoods(bool may_reorder) {
  const bool moved_valid = moved_.valid && moved_.step == steps_;
  moved_.valid = false;
  bool rebuild = moved_valid ? skin_lists_.needs_rebuild(moved_.displacements, particles_.position)
                             : skin_lists_.needs_rebuild(particles_.position);
  // The local skin test can keep the candidates for tens of steps while the particles mix,
  // and the cell order of the last renumbering decays meanwhile: kStaleOrder steps after
  // it, such a step renumbers (and rebuilds) all the same. (Where nothing moves, nothing is
  // renumbered.)
  if (!rebuild && skin_lists_.kept_by_local_test() && may_reorder && scene_.solver.spatial_sort &&
      last_reorder_ >= 0 && steps_ - last_reorder_ >= kStaleOrder)
    rebuild = true;
  if (rebuild) {
    if (may_reorder && scene_.solver.spatial_sort && (last_reorder_ < 0 || steps_ - last_reorder_ >= kReorderEvery)) {
      reorder_particles();
      last_reorder_ = steps_;
    } else {
      hash_.build(particles_.position);
    }
    // This step's rows are filtered after the rebuild: their storage stages its rows.
    skin_lists_.rebuild(hash_, particles_.position, &neighbours_.index);
    set_thread_shares();
  }
  hash_lag_ = skin_lists_.lag();
  // The density pass (compute_density_pressure, which runs where pressure is active)
  // filters each row as it sums it.
  filter_in_density_ = pressure_active_;
  if (!filter_in_density_) skin_lists_.neighbours(particles_.position, neighbours_);
}

// Without lists, the hash is rebuilt once a particle has moved the lists' skin from where it
// holds it (the lag its users search past stays as small as with lists), and then, at most
// every kReorderEvery steps, the particles are renumbered in its cell order first.
void System::update_hash() {
  const Index n = static_cast<Index>(particles_.size());
  Real lag2 = 0;
  const bool held = hash_positions_.size() == particles_.size();  // (empty before the first step)
  if (held) {
#pragma omp parallel for schedule(static) reduction(max : lag2) if (n > 4096)
    for (Index i = 0; i < n; ++i) {
      const Real d2 = (particles_.position[i] - hash_positions_[i]).squaredNorm();
      lag2 = std::max(lag2, d2 != d2 ? std::numeric_limits<Real>::infinity() : d2);  // NaN: rebuild
    }
  }
  hash_lag_ = std::sqrt(lag2);
  if (held && hash_lag_ < skin_lists_.skin()) return;
  if (scene_.solver.spatial_sort && (last_reorder_ < 0 || steps_ - last_reorder_ >= kReorderEvery)) {
    reorder_particles();
    last_reorder_ = steps_;
  } else {
    hash_.build(particles_.position);
  }
  hash_positions_ = particles_.position;
  hash_lag_ = 0;
}

// The density passes filter each row of this step's neighbours from the Verlet candidates
// just before they sum it, while the candidates' positions are in cache: one sweep of them
// instead of two (the filter's and the pass's). Same rows, same bits. Readies the list and
// the packed positions' storage; true when this step's rows are to be filtered.
bool System::start_filtering_in_density() {
  const bool filter = filter_in_density_;
  filter_in_density_ = false;
  const Index n = static_cast<Index>(particles_.size());
  if (filter) {
    prepare_filtered_rows(skin_lists_.candidates(), n, neighbours_);
    density_input_.resize(n);
  }
  return filter;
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
  std::vector<Vec3> anchor(anchor_.empty() ? 0 : n);
  for (Index k = 0; k < n; ++k) {
    handle_of[k] = handle_of_[new_to_old[k]];
    if (!anchor_.empty()) anchor[k] = anchor_[new_to_old[k]];
  }
  handle_of_.swap(handle_of);
  anchor_.swap(anchor);
  hash_.renumber_to_sorted_order();
  for (auto& e : extensions_) e->on_particles_changed(old_to_new, particles_.size());
}

void System::save_state(StateWriter& out) const {
  out.section("system");
  out(particles_), out(handle_of_), out(anchor_), out(emitter_accumulator_), out(rng_.state);
  out(time_), out(dt_), out(dt_prev_), out(allowed_dt_), out(last_limit_.dt), out(last_limit_.what);
  out(steps_), out(emitted_), out(drained_), out(external_work_), out(exchanged_energy_);
  out(last_reorder_), out(times_);
  out(skin_lists_.built_at()), out(skin_lists_.rebuilds()), out(hash_positions_);
  out(extensions_.size());
  for (const auto& e : extensions_) {
    out.section(e->name());
    e->save_state(out);
  }
}

void System::load_state(StateReader& in) {
  moved_ = {};
  in.section("system");
  in(particles_), in(handle_of_), in(anchor_), in(emitter_accumulator_), in(rng_.state);
  in(time_), in(dt_), in(dt_prev_), in(allowed_dt_), in(last_limit_.dt), in(last_limit_.what);
  in(steps_), in(emitted_), in(drained_), in(external_work_), in(exchanged_energy_);
  in(last_reorder_), in(times_);
  std::vector<Vec3> built_at;
  long rebuilds = 0;
  in(built_at), in(rebuilds), in(hash_positions_);
  if (!built_at.empty()) hash_.build(built_at);  // the hash the tearing queries saw
  if (!hash_positions_.empty()) hash_.build(hash_positions_);  // (a scene without lists)
  skin_lists_.restore(hash_, built_at, rebuilds);
  if (!built_at.empty()) skin_lists_.neighbours(particles_.position, neighbours_);
  std::size_t extensions = 0;
  in(extensions);
  if (extensions != extensions_.size())
    throw StateError("checkpoint: " + std::to_string(extensions) + " extensions saved, the scene builds " +
                     std::to_string(extensions_.size()));
  for (auto& e : extensions_) {
    in.section(e->name());
    e->load_state(in);
  }
}

MemoryUsage System::memory_usage() const {
  MemoryUsage out;
  const ParticleSet& p = particles_;
  out.add("particles.position", p.position);
  out.add("particles.velocity", p.velocity);
  out.add("particles.velocity_eval", p.velocity_eval);
  out.add("particles.acceleration", p.acceleration);
  out.add("particles.mass", p.mass);
  out.add("particles.density", p.density);
  out.add("particles.pressure", p.pressure);
  out.add("particles.material", p.material);
  out.add("particles.id", p.id);
  out.add("particles.flags", p.flags);
  for (const auto& [name, values] : p.attributes) out.add("particles.attributes", values);
  out.add("handles", handle_of_);
  out.add("handles", anchor_);
  out.add("drains", drain_keep_);
  hash_.add_memory_usage("hash", out);
  out.add("hash.positions", hash_positions_);
  skin_lists_.add_memory_usage("neighbours.verlet", out);
  neighbours_.add_memory_usage("neighbours.within_h", out);
  out.add("fluid_passes.force_input", force_input_);
  out.add("fluid_passes.force_input", force_input_single_);
  out.add("fluid_passes.force_input", force_viscosity_);
  out.add("fluid_passes.thread_shares", thread_shares_.start);
  out.add("fluid_passes.thread_shares", chunk_work_);
  out.add("fluid_passes.density_input", density_input_);
  out.add("fluid_passes.pressure_correction", force_pressure_);
  out.add("fluid_passes.pressure_correction", correction_input_);
  for (const auto& e : extensions_) e->add_memory_usage(out);
  return out;
}

void System::add_extension(std::unique_ptr<Extension> extension) { extensions_.push_back(std::move(extension)); }

void System::step() {
  const auto t0 = Clock::now();
  if (scene_.solver.adaptive_dt) {
    dt_prev_ = dt_;
    dt_ = choose_dt();
  }
  // 1. Neighbour lists, all particles (renumbered by cell at the first step and now and then),
  // when anything reads them.
  bool neighbours_needed = pressure_active_, hash_needed = false;
  for (const auto& e : extensions_) {
    neighbours_needed = neighbours_needed || e->needs_neighbours();
    hash_needed = hash_needed || e->needs_hash();
  }
  if (neighbours_needed) {
    // The first step renumbers the particles (where sorting is on), which needs a rebuild.
    if (last_reorder_ < 0 && scene_.solver.spatial_sort) skin_lists_.invalidate();
    update_neighbourhoods(true);
  } else if (hash_needed) {
    update_hash();
  }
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

  // 6. Leapfrog for every moving particle; handles follow their paths (and count their work).
  integrate();
  time_ += dt();
  ++steps_;
  const auto t6 = Clock::now();
  times_.integrate += std::chrono::duration<double>(t6 - t5).count();

  if (!scene_.emitters.empty()) emit();
  if (!scene_.drains.empty()) drain();
  times_.emit += seconds_since(t6);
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
  if (scene_.solver.pressure_gradient_correction) compute_pressure_corrections();
}

template <bool kAllInPressure>
void System::density_pressure_pass() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real self_w = poly6_.value_r2(0);
  const bool number_density = number_density_;
  const bool filter = start_filtering_in_density();
  const NeighbourList& candidates = skin_lists_.candidates();
  const Real radius2 = skin_lists_.radius() * skin_lists_.radius();
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  auto in_pressure = [&](Index j) { return kAllInPressure || materials_[p.material[j]].takes_part_in_pressure; };
  const Real scale = sim_scale(), h2 = smoothing_radius() * smoothing_radius();
  const Real image_bound = smoothing_radius() / scale * kImageBoundSlack;
  const Poly6Kernel poly6 = poly6_;
  auto density_pressure_of = [&](Index i) {
    const MaterialInfo& mi = materials_[p.material[i]];
    if (!kAllInPressure && !mi.takes_part_in_pressure) return;
    // rho_i = sum_j m_j W_poly6(r_ij), self term included (FLUIDS v.2 leaves it out); or,
    // with number_density, m_i sum_j W_poly6(r_ij) (each neighbour weighs m_i).
    auto weight = [&](Index j) { return number_density ? p.mass[i] : p.mass[j]; };
    Real rho = p.mass[i] * self_w;
    for (std::uint32_t k = offset[i]; k < ends[i]; ++k) {
      const Index j = index[k];
      if (!in_pressure(j)) continue;
      rho += weight(j) * poly6.value_r2((p.position[i] - p.position[j]).squaredNorm() * scale * scale);
    }
    WallList near;
    const int walls = walls_near(i, near);
    for (int w = 0; w < walls; ++w) {
      const Vec3& xi = p.position[i];
      const Real di = near[w].distance(xi);
      const Real r2_self = (xi - near[w].mirror(xi)).squaredNorm() * scale * scale;
      if (r2_self < h2) rho += p.mass[i] * poly6.value_r2(r2_self);
      for (std::uint32_t k = offset[i]; k < ends[i]; ++k) {
        const Index j = index[k];
        if (!in_pressure(j)) continue;
        if (di + near[w].distance(p.position[j]) >= image_bound) continue;
        const Real r2 = (xi - near[w].mirror(p.position[j])).squaredNorm() * scale * scale;
        if (r2 < h2) rho += weight(j) * poly6.value_r2(r2);
      }
    }
    p.density[i] = rho;
    Real pressure = mi.stiffness * (rho - mi.rest_density);  // FLUIDS v.2: k_int (rho - rho_0)
    if (mi.clamp_negative_pressure && pressure < 0) pressure = 0;
    p.pressure[i] = pressure;
  };
  DensityInput* in = density_input_.data();
  const Real* packed = reinterpret_cast<const Real*>(in);
  const neighbour_filter::ThreadShares* shares = this_step_shares();
#pragma omp parallel
  {
    if (filter) {
      const auto [first, last] = neighbour_filter::for_each_row_particles(filter, candidates, n, neighbours_, shares);
      for (Index i = first; i < last; ++i) in[i] = {p.position[i].x(), p.position[i].y(), p.position[i].z(), p.mass[i]};
#pragma omp barrier
    }
    // Every row is filtered (extensions may read it), also where i is not in pressure.
    neighbour_filter::for_each_row(filter, candidates, packed, radius2, n, neighbours_, shares, density_pressure_of);
  }
}

bool System::single_precision_forces_apply() const {
#if defined(__AVX2__)
  return pressure_active_ && all_in_pressure_ && uniform_viscosity_;
#else
  return false;
#endif
}

void System::compute_forces() {
  walls_in_force_pass_ = false;
#if defined(__AVX2__)
  if (pressure_active_ && all_in_pressure_) {
    // Without extensions (whose forces come before the walls') the pass adds the walls'
    // force to each acceleration it sets, in the order walls_.apply() would.
    walls_in_force_pass_ = extensions_.empty();
    if (!uniform_viscosity_) uniform_fluid_forces<true>();
    else if (scene_.solver.single_precision_forces) uniform_fluid_forces_single();
    else uniform_fluid_forces<false>();
  } else
#endif
  if (pressure_active_ && all_in_pressure_)
    force_pass<true>();
  else
    force_pass<false>();
  ParticleSet& p = particles_;
  for (auto& e : extensions_) e->accumulate_forces(*this);
  // Where nothing comes after the walls' force (no colliders), integrate() adds it in its own
  // team, particle by particle before advancing it: the same operations, one team fewer.
  if (!walls_in_force_pass_ && !walls_in_integrate()) walls_.apply(p, time_);
  colliders_.apply(p, dt());
}

void System::set_thread_shares() {
  constexpr Index kChunk = NeighbourList::kFilterChunk;
  const Index n = static_cast<Index>(particles_.size());
  const int threads = omp_get_max_threads();
  const NeighbourList& candidates = skin_lists_.candidates();
  const Index chunks = (n + kChunk - 1) / kChunk;
  chunk_work_.resize(chunks);
  const std::array<WallPlane, 6> walls = walls_.planes(time_);
  const Real h_scene = smoothing_radius() / sim_scale();
  const bool mirror = scene_.domain.mirror;
#pragma omp parallel for schedule(static) if (n > 4096)
  for (Index chunk = 0; chunk < chunks; ++chunk) {
    double work = 0;
    for (Index i = chunk * kChunk; i < std::min(n, (chunk + 1) * kChunk); ++i) {
      int near = 0;
      if (mirror)
        for (const WallPlane& w : walls) near += w.distance(particles_.position[i]) < h_scene;
      work += static_cast<double>(candidates.offset[i + 1] - candidates.offset[i]) * (1 + near);
    }
    chunk_work_[chunk] = work;
  }
  double total = 0;
  for (const double w : chunk_work_) total += w;
  // Thread t starts at the first chunk whose preceding work reaches t / threads of the total.
  thread_shares_.start.assign(threads + 1, n);
  thread_shares_.start[0] = 0;
  double before = 0;
  int thread = 1;
  for (Index chunk = 0; chunk < chunks && thread < threads; ++chunk) {
    while (thread < threads && before >= total * thread / threads) thread_shares_.start[thread++] = chunk * kChunk;
    before += chunk_work_[chunk];
  }
}

// This thread's run of particles in the leapfrog: the run it summed forces for where there
// are neighbour lists (thread_shares_, or neighbour_filter::balanced_run), whose
// accelerations and positions its core then holds; an even split otherwise.
std::pair<Index, Index> System::thread_run() const {
  const Index n = static_cast<Index>(particles_.size());
  Index first = 0, last = 0;
  const neighbour_filter::ThreadShares* shares = this_step_shares();
  if (n > 0 && neighbours_.offset.size() == particles_.size() + 1 && shares && shares->of_this_thread(first, last))
    return {first, last};
  if (n > 0 && neighbours_.offset.size() == particles_.size() + 1)
    return neighbour_filter::balanced_run(neighbours_.offset.data(), n, 1);
  const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
  return {static_cast<Index>(static_cast<long>(n) * thread / threads),
          static_cast<Index>(static_cast<long>(n) * (thread + 1) / threads)};
}

template <bool kAllInPressure>
void System::force_pass() {
  ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  const Real scale = sim_scale(), h = smoothing_radius();
  const Real image_bound = h / scale * kImageBoundSlack;
  const SpikyKernel spiky = spiky_;
  const ViscosityKernel viscosity = viscosity_;
  const std::uint32_t* offset = neighbours_.offset.data();
  const std::uint32_t* ends = neighbours_.ends();
  const Index* index = neighbours_.index.data();
  auto in_pressure = [&](Index j) { return kAllInPressure || materials_[p.material[j]].takes_part_in_pressure; };
#pragma omp parallel for schedule(dynamic, 256)  // each particle writes only its own slots
  for (Index i = 0; i < n; ++i) {
    Vec3 a_sph = Vec3::Zero();
    const MaterialInfo& mi = materials_[p.material[i]];
    if (pressure_active_ && (kAllInPressure || mi.takes_part_in_pressure)) {
      const Vec3& xi = p.position[i];
      const Vec3& vi = p.velocity_eval[i];
      const Real* pressure = force_pressure();
      const Real pi = pressure[i], rhoi = p.density[i];
      // a_i += m_j [-(p_i + p_j) grad W_spiky + mu lap W_visc (v_j - v_i)] / (rho_i rho_j)
      // (Muller 2003 eqs. 10 and 14; mu is the pair's mean). Muller and FLUIDS v.2 halve the
      // pressure term, which makes a linear pressure field push with half its gradient (a
      // column then needs twice rho g d to stand); without the 1/2 the sum gives grad p / rho.
      // r is the pair's distance in metres, rij = (x_i - x_j) in metres.
      auto add_pair = [&](Index j, const Vec3& rij, Real r, const Vec3& vj) {
        Vec3 term = (-(pi + pressure[j])) * spiky.gradient(rij, r);
        // One viscosity for every material: the pair's mean is that value (same bits).
        const Real mu = uniform_viscosity_ ? 0.5 * (mi.viscosity + mi.viscosity)
                                           : 0.5 * (mi.viscosity + materials_[p.material[j]].viscosity);
        if (mu > 0) term += (mu * viscosity.laplacian(r)) * (vj - vi);
        a_sph += term * (p.mass[j] / (rhoi * p.density[j]));
      };
      // Neighbour j at xj (itself or its mirror image), moving at vj.
      auto add_neighbour = [&](Index j, const Vec3& xj, const Vec3& vj) {
        const Vec3 rij = (xi - xj) * scale;
        const Real r = rij.norm();
        if (r >= h) return;
        add_pair(j, rij, r, vj);
      };
      for (std::uint32_t k = offset[i]; k < ends[i]; ++k) {
        const Index j = index[k];
        if (in_pressure(j)) add_neighbour(j, p.position[j], p.velocity_eval[j]);
      }
      // Mirror images (of i itself and of its neighbours) across the walls within h.
      WallList near;
      const int walls = walls_near(i, near);
      for (int w = 0; w < walls; ++w) {
        const Real di = near[w].distance(xi);
        add_neighbour(i, near[w].mirror(xi), near[w].mirror_velocity(vi));
        for (std::uint32_t k = offset[i]; k < ends[i]; ++k) {
          const Index j = index[k];
          if (!in_pressure(j)) continue;
          if (di + near[w].distance(p.position[j]) >= image_bound) continue;
          add_neighbour(j, near[w].mirror(p.position[j]), near[w].mirror_velocity(p.velocity_eval[j]));
        }
      }
    }
    p.acceleration[i] = total_acceleration(i, a_sph);
  }
}

Vec3 System::with_own_image_forces(Index i, const WallList& near, int walls, Real pressure_i, Real mu, Real sum_x,
                                   Real sum_y, Real sum_z) const {
  const ParticleSet& p = particles_;
  Vec3 sum(sum_x, sum_y, sum_z);
  const Vec3 &xi = p.position[i], &vi = p.velocity_eval[i];
  const Real scale = sim_scale(), h = smoothing_radius();
  for (int w = 0; w < walls; ++w) {
    const Vec3 rij = (xi - near[w].mirror(xi)) * scale;
    const Real r = rij.norm();
    if (r >= h) continue;
    Vec3 term = (-(pressure_i + pressure_i)) * spiky_.gradient(rij, r);
    if (mu > 0) term += (mu * viscosity_.laplacian(r)) * (near[w].mirror_velocity(vi) - vi);
    sum += term * (p.mass[i] / p.density[i]);
  }
  return sum;
}

Vec3 System::handle_load(std::size_t h) const {
  Vec3 f = Vec3::Zero();  // serial, in particle order
  for (std::size_t i = 0; i < particles_.size(); ++i)
    if (handle_of_[i] == static_cast<std::int32_t>(h))
      f += particles_.mass[i] * (particles_.acceleration[i] - scene_.solver.gravity);
  return f;
}

void System::handle_paths_at(Real t, std::vector<HandleAt>& out) const {
  out.resize(scene_.handles.size());  // (allocates at the first step only)
  for (std::size_t h = 0; h < scene_.handles.size(); ++h) {
    const std::vector<Keyframe>& path = scene_.handles[h].path;
    out[h] = {path_offset(path, t), path_velocity(path, t) * sim_scale()};
  }
}

// The handle particles push the rest with minus the force they feel from it; over this step
// that does -m (a - g) . v dt of work, v the path's velocity (midpoint of the step): the
// terms of the particles [first, last) in `terms`, in particle order.
void System::collect_handle_work(Index first, Index last, std::vector<Real>& terms) const {
  terms.clear();
  for (Index i = first; i < last; ++i) {
    if (handle_of_[i] < 0) continue;
    const Vec3& v = handle_midstep_[handle_of_[i]].velocity;  // m/s
    terms.push_back(particles_.mass[i] * (particles_.acceleration[i] - scene_.solver.gravity).dot(v));
  }
}

Real System::potential_energy() const {
  Real e = 0;
  for (std::size_t i = 0; i < particles_.size(); ++i)
    e -= particles_.mass[i] * scene_.solver.gravity.dot(particles_.position[i] * sim_scale());
  return e;
}

void System::integrate() {
  // Handles and fixed particles: positions prescribed, velocity that of the path.
  const Index n = static_cast<Index>(particles_.size());
  const bool handles = !scene_.handles.empty();
  if (handles) handle_paths_at(time_ + 0.5 * dt(), handle_midstep_);
  handle_paths_at(time_ + dt(), handle_at_);
  auto prescribe = [&](Index first, Index last) {
    for (Index i = first; i < last; ++i) {
      if (particles_.flags[i] & kFixed) {
        particles_.velocity[i].setZero();
        particles_.velocity_eval[i].setZero();
      } else if (handle_of_[i] >= 0) {
        const HandleAt& handle = handle_at_[handle_of_[i]];
        particles_.position[i] = anchor_[i] + handle.offset;
        particles_.velocity[i] = handle.velocity;
        particles_.velocity_eval[i] = handle.velocity;
      }
    }
  };
  // Each thread advances the run of particles it summed the forces of (thread_run).
  // With candidate lists, the threads also measure how far their particles have moved since
  // the lists were built (the next step's rebuild check).
  const bool measure = skin_lists_.built_at().size() == particles_.size() && n > 0;
  const bool walls = walls_in_integrate();
  const WallSet walls_now = walls ? walls_.walls_at(time_) : WallSet{};
  constexpr int kMaxThreads = 64;
  std::array<SkinNeighbourLists::Displacements, kMaxThreads> part{};
  int threads_used = 1;
  const int team = std::min(omp_get_max_threads(), kMaxThreads);
  if (handles && handle_work_.size() < static_cast<std::size_t>(team)) handle_work_.resize(team);
#pragma omp parallel if (n > 4096) num_threads(team)
  {
    const int thread = omp_get_thread_num();
#pragma omp single nowait
    threads_used = omp_get_num_threads();
    const auto [first, last] = thread_run();
    // The handles' work from the accelerations before the walls' force, each thread its own
    // particles' (a serial pass over every particle read the other cores' accelerations, and
    // their next writes to those lines then waited on it).
    if (handles) collect_handle_work(first, last, handle_work_[thread]);
    if (walls)  // (compute_forces left the walls' force to this pass)
      for (Index i = first; i < last; ++i)
        if (!(particles_.flags[i] & (kFixed | kKinematic)))
          particles_.acceleration[i] += walls_.acceleration(particles_, i, walls_now);
    leapfrog_advance_range(particles_, dt_, sim_scale(), dt_prev_, first, last);
    prescribe(first, last);
    if (measure) part[thread] = skin_lists_.displacements(particles_.position, first, last);
  }
  if (handles) {
    // The threads' runs follow each other in particle order: the sum has the same order,
    // and so the same bits, at any thread count.
    Real work = 0;
    for (int t = 0; t < threads_used; ++t)
      for (Real term : handle_work_[t]) work -= term;
    external_work_ += work * dt();
  }
  moved_ = {};
  if (measure) {
    for (int t = 0; t < threads_used; ++t) moved_.displacements.merge(part[t]);
    moved_.valid = true;
    moved_.step = steps_ + 1;  // (step() counts this step after integrate())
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
      exchanged_energy_ += emitter_mass_[e] * (0.5 * em.speed * em.speed - scene_.solver.gravity.dot(x * sim_scale()));
      handle_of_.push_back(-1);
      if (!scene_.handles.empty()) anchor_.push_back(x);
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
  std::vector<std::uint8_t>& keep = drain_keep_;  // reused: no allocation in the step
  keep.assign(n, 1);
  bool any = false;
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& d : scene_.drains)
      if (d.shape.contains(particles_.position[i])) {
        keep[i] = 0;
        any = true;
        break;
      }
  if (!any) return;
  for (std::size_t i = 0; i < n; ++i)
    if (!keep[i])
      exchanged_energy_ -= particles_.mass[i] * (0.5 * particles_.velocity_eval[i].squaredNorm() -
                                                 scene_.solver.gravity.dot(particles_.position[i] * sim_scale()));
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
    if (!anchor_.empty()) anchor_[w] = anchor_[r];
    ++w;
  }
  handle_of_.resize(w);
  if (!anchor_.empty()) anchor_.resize(w);
  for (auto& e : extensions_) e->on_particles_changed(old_to_new, particles_.size());
}

}  // namespace sph
