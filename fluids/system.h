// The FLUIDS-style particle system: one particle set, one spatial hash, one leapfrog
// integrator, and the unified step of DESIGN.md for every material. Fluid SPH (Muller et al.
// 2003, as in FLUIDS v.2) is built in; other materials plug in as extensions.
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "common/colliders.h"
#include "common/kernels.h"
#include "common/neighbour_filter.h"
#include "common/particles.h"
#include "common/random.h"
#include "common/scene.h"
#include "common/spatial_hash.h"
#include "common/walls.h"
#include "fluids/extension.h"
#include "fluids/materials.h"

namespace sph {

// Wall-clock seconds spent in each phase of the step, summed since the start.
struct PhaseTimes {
  double hash = 0, density = 0, state = 0, topology = 0, forces = 0, integrate = 0, emit = 0;
  double total() const { return hash + density + state + topology + forces + integrate + emit; }
};
template <class Archive>
void state_fields(Archive& a, PhaseTimes& t) {
  a(t.hash), a(t.density), a(t.state), a(t.topology), a(t.forces), a(t.integrate), a(t.emit);
}

struct SystemSetup {
  Scene scene;                         // validated scene (units, solver, domain, boundaries, ...)
  std::vector<MaterialInfo> materials; // same order as scene.materials
  ParticleSet particles;               // initial particles, materials and flags assigned
  std::vector<std::int32_t> handle_of; // per particle: index into scene.handles, or -1
  std::vector<Real> emitter_mass;      // per emitter: mass of each emitted particle
};

class System {
 public:
  explicit System(SystemSetup setup);

  void add_extension(std::unique_ptr<Extension> extension);

  // Advances one time step: dt, or with the adaptive step (solver.dt_policy "adaptive")
  // min(dt, courant * stable_step().dt), chosen at the start of the step.
  void step();

  ParticleSet& particles() {
    moved_.valid = false;  // (the caller may move particles: the step's own check is stale)
    return particles_;
  }
  const ParticleSet& particles() const { return particles_; }
  const Scene& scene() const { return scene_; }
  // Whether solver.fluid_precision "single" applies to this scene: an AVX2 build, SPH
  // pressure on every material and one viscosity for all (with several, the force pass is
  // vectorised too, but stays double).
  bool single_precision_forces_apply() const;
  const std::vector<MaterialInfo>& materials() const { return materials_; }
  // The hash as of the last neighbour-list rebuild (cells h + skin; see skin_lists()), or,
  // in a scene without lists whose extensions need_hash(), of its own last build.
  const SpatialHash& hash() const { return hash_; }
  // How far (scene units), at most, a particle is from the position hash() holds for it.
  Real hash_lag() const { return hash_lag_; }
  // This step's neighbours within h (strictly), indices only, at the positions the step
  // started from; each row in a deterministic order that does not depend on the thread count.
  // Empty (no rows) in a scene where nothing reads them: no SPH pressure, no extension that
  // needs_neighbours().
  const NeighbourList& neighbours() const { return neighbours_; }
  const SkinNeighbourLists& skin_lists() const { return skin_lists_; }
  const std::vector<std::unique_ptr<Extension>>& extensions() const { return extensions_; }

  // The step being taken (inside step()) or last taken; before the first, the scene's dt.
  Real dt() const { return dt_; }
  // --- the adaptive step (fluids/time_step.cpp) ---
  bool adaptive_dt() const { return scene_.solver.adaptive_dt; }
  // The largest stable step of the present state (speeds, accelerations, materials, walls,
  // colliders, extensions), before the Courant number.
  StepLimit stable_step() const;
  // The last step's limit, and the step it allowed (min(dt, courant * limit), before being
  // cut short to land on the time limit): below solver.dt_min the run is unstable.
  const StepLimit& last_limit() const { return last_limit_; }
  Real allowed_dt() const { return allowed_dt_; }
  // The adaptive step does not step past this time (s): a run of a given duration ends on it.
  void set_time_limit(Real t) { time_limit_ = t; }
  Real time() const { return time_; }
  long step_count() const { return steps_; }
  Real sim_scale() const { return scene_.units.sim_scale; }
  Real smoothing_radius() const { return scene_.solver.smoothing_radius; }  // h, metres
  const PhaseTimes& phase_times() const { return times_; }
  bool has_fluid_passes() const { return pressure_active_; }

  long particles_emitted() const { return emitted_; }
  long particles_drained() const { return drained_; }
  // Anchor (start) position of every particle, for the handles' particles to follow their
  // paths from, scene units; empty in a scene without handles.
  const std::vector<Vec3>& handle_anchor() const { return anchor_; }
  const std::vector<std::int32_t>& handle_of() const { return handle_of_; }

  // --- loads and the energy budget (stats.csv) ---
  // The force (N) the rest of the system exerts on the particles of handle h (their own
  // weight excluded), from this step's accelerations: what a load cell in the handle reads.
  Vec3 handle_load(std::size_t h) const;
  // The force (N) the particles (of `material` only, when >= 0) exert on collider c in their
  // present state.
  Vec3 collider_load(std::size_t c, std::int32_t material = -1) const {
    return colliders_.load(particles_, c, dt(), material);
  }
  // Work (J) the handles have done on the rest of the system so far.
  Real external_work() const { return external_work_; }
  // Gravitational potential energy (J): sum -m g . x, x in metres (uniform gravity only).
  Real potential_energy() const;
  // Energy (J) emitted particles brought in less what drained particles took out, each
  // counted as 1/2 m |v|^2 - m g . x: the emitters' and drains' share of the energy budget.
  Real exchanged_energy() const { return exchanged_energy_; }

  // --- checkpoints (common/state_io.h) ---
  // Everything a step changes: the particles, the handles' anchors, the emitters'
  // accumulators and random state, the clock and counters, the phase times, the positions
  // the Verlet candidates were built at, then each extension's state in order. load_state
  // expects a system built from the same scene, with the same extensions; after it the
  // system steps on with the same bits as the one that was saved.
  void save_state(StateWriter& out) const;
  void load_state(StateReader& in);

  // What the system's arrays hold (their capacity), by name: the particles, the hash, the
  // neighbour lists, the passes' packed inputs, then each extension's ("elastic.", ...).
  MemoryUsage memory_usage() const;

 private:
  void update_neighbourhoods(bool may_reorder);
  void update_hash();  // the hash alone, rebuilt once it lags by the skin
  void reorder_particles();
  std::pair<Index, Index> thread_run() const;  // inside a parallel region
  // Sets thread_shares_ after a rebuild of the candidates: each thread's run of whole chunks
  // of particles, balanced by the work of their sums (a candidate each, and one more for
  // each mirror wall within h: the passes sum the wall images of every neighbour again).
  // The density passes, the vectorised force passes and the leapfrog then give a thread the
  // same particles until the next rebuild (the scalar force pass schedules dynamically).
  void set_thread_shares();
  // thread_shares_ where they were set for the present particles; else nullptr (the passes
  // then balance by the rows' entries).
  const neighbour_filter::ThreadShares* this_step_shares() const {
    const std::vector<Index>& start = thread_shares_.start;
    return !start.empty() && start.back() == static_cast<Index>(particles_.size()) ? &thread_shares_ : nullptr;
  }
  // The walls within h of a particle under the mirror boundary: pointers into wall_planes_
  // (left uninitialised, so a scene without the mirror boundary pays nothing for the list).
  struct WallList {
    std::array<const WallPlane*, 6> plane;
    const WallPlane& operator[](int w) const { return *plane[w]; }
  };
  int walls_near(Index i, WallList& near) const { return scene_.domain.mirror ? mirror_walls_near(i, near) : 0; }
  // Mirror boundary (scene.domain.mirror): the walls within h of particle i, so its density
  // and forces also sum over the mirror images of its neighbours (and of itself). An image of
  // a neighbour within h of x_i is always the image of a neighbour already in i's list (for
  // particles on the domain side), so no second search is needed. (Inline: the passes call
  // it for every particle.)
  int mirror_walls_near(Index i, WallList& near) const {
    const Real h_scene = smoothing_radius() / sim_scale();
    int count = 0;
    for (const WallPlane& w : wall_planes_)
      if (w.distance(particles_.position[i]) < h_scene) near.plane[count++] = &w;
    return count;
  }
  void compute_density_pressure();
  bool start_filtering_in_density();
  template <bool kAllInPressure>
  void density_pressure_pass();
  void compute_forces();
  template <bool kAllInPressure>
  void force_pass();
  void compute_pressure_corrections();  // force_pressure_ (fluids/pressure_correction.cpp)
  void uniform_pressure_corrections();  // (AVX2 builds)
  // p_i / m_i, m_i = tr(M_i) / 3 bounded below.
  static Real corrected_pressure(Real pressure, Real moment_trace);
  // The sum (sum_x, sum_y, sum_z) with the pressure and viscosity terms, times m_i / rho_i, of
  // particle i's own mirror images across the `walls` walls near it added, in wall order (the
  // vectorised force passes add them after their lanes; mu: particle i's viscosity). The sum
  // comes in registers: passed as a Vec3 it went through memory for every particle, walls
  // or not, and reading it back whole stalled store forwarding (half the samples of the
  // force pass of a solid without pressure).
  Vec3 with_own_image_forces(Index i, const WallList& near, int walls, Real pressure_i, Real mu, Real sum_x,
                             Real sum_y, Real sum_z) const;
  // SPH acceleration plus the acceleration limit, gravity and point gravity.
  Vec3 total_acceleration(Index i, Vec3 a_sph) const {  // (inline: once per particle per step)
    // The FLUIDS "speed limit" caps the SPH acceleration, not the velocity.
    const Real limit = scene_.solver.acceleration_limit;
    if (limit > 0) {
      const Real len = a_sph.norm();
      if (len > limit) a_sph *= limit / len;
    }
    Vec3 a = a_sph + scene_.solver.gravity;
    if (const auto& pg = scene_.solver.point_gravity) {
      const Vec3 d = pg->center - particles_.position[i];
      const Real len = d.norm();
      if (len > 0) a += (pg->strength / len) * d;
    }
    return a;
  }
  // Mirror images of neighbour j across a wall with i at distance d_i from it can be within
  // h only if d_i + d_j < h (the image's offset along the normal is d_i + d_j). The bound
  // has slack, so it skips only images the exact test would reject too.
  static constexpr Real kImageBoundSlack = 1 + 1e-9;
  void uniform_fluid_density();  // (AVX2 builds)
  // The acceleration a vectorised force pass sets for particle i from its SPH sum: with the
  // walls' force added where compute_forces asked for it (walls_in_force_pass_), which is
  // what walls_.apply() would add after the pass, with the same bits, but without its sweep.
  Vec3 fluid_acceleration(Index i, const Vec3& a_sph, const WallSet& walls) const {
    Vec3 a = total_acceleration(i, a_sph);
    if (walls_in_force_pass_ && !(particles_.flags[i] & (kFixed | kKinematic)))
      a += walls_.acceleration(particles_, i, walls);
    return a;
  }
  // (AVX2 builds) kPairViscosity: materials of different viscosities, each pair taking their
  // mean (as force_pass); otherwise one viscosity for all.
  template <bool kPairViscosity>
  void uniform_fluid_forces();
  void uniform_fluid_forces_single();  // solver.fluid_precision = "single" (AVX2 builds)
  // Whether particle i (pressure pi) and every neighbour in its row [begin, end) have zero
  // pressure: the force passes without viscosity then leave the row's pairs out (their terms
  // are exact zeros; fluids/system_simd.cpp).
  static bool pressure_free_row(const Real* pressure, Real pi, const Index* index, std::uint32_t begin,
                                std::uint32_t end);
  Real choose_dt();
  void find_stable_step(StepLimit& out) const;
  void integrate();
  void collect_handle_work(Index first, Index last, std::vector<Real>& terms) const;
  void emit();
  void drain();
  void particles_changed(const std::vector<Index>& old_to_new);

  Scene scene_;
  std::vector<MaterialInfo> materials_;
  ParticleSet particles_;
  std::vector<std::int32_t> handle_of_;
  std::vector<Vec3> anchor_;
  // Scratch per handle: its path's offset (scene units) and velocity (m/s) at one time,
  // evaluated once per step for all of its particles (handle_paths_at): at the step's end
  // and at its midpoint (for the handles' work).
  struct HandleAt {
    Vec3 offset, velocity;
  };
  std::vector<HandleAt> handle_at_, handle_midstep_;
  void handle_paths_at(Real t, std::vector<HandleAt>& out) const;
  std::vector<std::vector<Real>> handle_work_;  // scratch per thread: collect_handle_work's terms
  std::vector<Real> emitter_mass_;
  std::vector<Real> emitter_accumulator_;
  std::vector<std::uint8_t> drain_keep_;  // drain(): which particles stay
  SplitMix64 rng_;

  SpatialHash hash_;
  SkinNeighbourLists skin_lists_;  // Verlet lists: candidates within h + skin
  NeighbourList neighbours_;
  Poly6Kernel poly6_;
  SpikyKernel spiky_;
  ViscosityKernel viscosity_;
  BoxWalls walls_;
  std::array<WallPlane, 6> wall_planes_;  // this step's walls (mirror boundary)
  bool walls_in_force_pass_ = false;       // compute_forces: the force pass adds the walls' force
  // Else, where no colliders come after the walls' force, integrate() adds it.
  bool walls_in_integrate() const { return !walls_in_force_pass_ && colliders_.list.empty(); }
  Colliders colliders_;
  // What the vectorised force loop reads of each neighbour, one cache line per particle.
  struct alignas(64) ForceInput {
    Real x, y, z, vx, vy, vz;  // position (metres), velocity_eval
    Real mass_over_density;    // q = m / rho
    Real pressure_q;           // p q (p the force pass's pressure)
  };
  std::vector<ForceInput> force_input_;
  std::vector<Real> force_viscosity_;  // uniform_fluid_forces<true>: each particle's material viscosity
  struct alignas(32) ForceInputSingle {  // uniform_fluid_forces_single: position in scene units, in floats
    float x, y, z, vx, vy, vz, pressure, mass_over_density;
  };
  std::vector<ForceInputSingle> force_input_single_;
  struct alignas(32) DensityInput {
    Real x, y, z, mass;
  };
  std::vector<DensityInput> density_input_;
  // solver.pressure_gradient_correction (held only where it is on): the pressure each
  // particle pushes with, p_i / m_i, and the positions and volumes m_i / rho_i m_i sums.
  std::vector<Real> force_pressure_;
  struct alignas(32) VolumeInput {
    Real x, y, z, volume;
  };
  std::vector<VolumeInput> correction_input_;
  // The pressures the force passes read: p_i, or p_i / m_i where the gradient is corrected.
  const Real* force_pressure() const {
    return force_pressure_.empty() ? particles_.pressure.data() : force_pressure_.data();
  }
  std::vector<std::unique_ptr<Extension>> extensions_;

  bool pressure_active_ = false;  // some material takes part in SPH pressure
  bool all_in_pressure_ = false;  // every material takes part (no per-neighbour material test)
  bool uniform_viscosity_ = false;  // every material has the same viscosity
  bool number_density_ = false;     // rho_i = m_i sum_j W_ij (see the constructor)
  // Particles are renumbered in cell order (memory locality) at the first rebuild of the
  // candidate lists at least this many steps after the last renumbering.
  static constexpr long kReorderEvery = 20;
  static constexpr long kStaleOrder = 2 * kReorderEvery;  // (update_neighbourhoods)
  // Skin of the neighbour candidates, as a fraction of h (measured: docs/performance.md).
  static constexpr Real kSkinFraction = 0.2;
  long last_reorder_ = -1;  // step of the last renumbering (-1: never)
  Real hash_lag_ = 0;       // see hash_lag()
  std::vector<Vec3> hash_positions_;  // where the hash holds the particles (update_hash only)
  // This step's neighbours are left to the density pass to filter from the candidates
  // (update_neighbourhoods sets it where that pass runs).
  bool filter_in_density_ = false;
  // The Verlet displacement check, done by the leapfrog's threads on the particles they have
  // just advanced (in cache) instead of in a pass of its own; good for the next step only.
  struct MovedSinceRebuild {
    bool valid = false;
    long step = -1;  // the step count it was taken at
    SkinNeighbourLists::Displacements displacements;
  } moved_;
  std::vector<bool> material_present_;  // at the start or from an emitter
  neighbour_filter::ThreadShares thread_shares_;  // set_thread_shares
  std::vector<double> chunk_work_;                // set_thread_shares: work per chunk
  // The adaptive step's limits by name (StepLimit::what), built once.
  struct LimitNames {
    std::vector<std::string> sound_speed, viscosity, collider;  // per material, per collider
    std::string acceleration = "acceleration", walls = "walls", none = "none";
  } limit_names_;
  Real time_ = 0;
  Real dt_ = 0, dt_prev_ = 0;  // this (or the last) step and the one before
  Real allowed_dt_ = 0;
  StepLimit last_limit_;
  Real time_limit_ = std::numeric_limits<Real>::infinity();
  long steps_ = 0;
  long emitted_ = 0, drained_ = 0;
  Real external_work_ = 0;
  Real exchanged_energy_ = 0;
  PhaseTimes times_;
};

}  // namespace sph
