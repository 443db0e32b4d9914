// The tearing subsystem in the unified step (paper section 3.1; DESIGN.md step 4): the crack
// criterion seeds fracture disks, scheduled cuts add their own, each disk grows over G steps
// and lowers the visibility of the elastic pairs it crosses, and pairs that lose sight of
// each other (A >= 1) or stretch past 2.5 h are dropped for good.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "elastic/elastic_solid.h"
#include "fluids/extension.h"
#include "fracture/cut_schedule.h"
#include "fracture/fibres.h"
#include "fracture/fracture_disk.h"
#include "fracture/tearing_material.h"

namespace sph {

// One row of tears.csv: a disk that has finished growing.
struct TearRecord {
  long step = 0;            // the step its growth finished in
  Real time = 0;            // s, at the end of that step
  FractureDisk disk;        // full radius; centre where it last was; metres
  std::string source;       // seeding particle id, or the cut's name
  long pairs_touched = 0;   // pairs it gave some opacity
  long pairs_broken = 0;    // of those, pairs dropped in a step this disk added to them
};
template <class Archive>
void state_fields(Archive& a, TearRecord& r) {
  a(r.step), a(r.time), a(r.disk), a(r.source), a(r.pairs_touched), a(r.pairs_broken);
}

class Tearing : public Extension {
 public:
  // A pair is dropped when its current length exceeds this many kernel supports (NOTES.md).
  static constexpr Real kBreakLength = 2.5;

  // Per particle, values that regions or particle files set over the material's (NaN, or an
  // empty vector: the material's).
  struct ParticleMaps {
    std::vector<Real> rigidity, threshold, penalty;
    std::vector<Vec3> fibre;  // reference fibre direction (scene frame)
  };
  // params[m] / fibres[m]: the tearing and fibre blocks of material m, if any. `schedule`:
  // the scene's cuts (metres).
  Tearing(ElasticSolid& elastic, const System& system, std::vector<std::optional<TearingParams>> params,
          ParticleMaps maps = {}, CutSchedule schedule = {}, std::vector<std::optional<FibreParams>> fibres = {});

  std::string name() const override { return "tearing"; }
  bool needs_hash() const override { return true; }  // the spatial hash finds a disk's pairs
  void update_topology(System& system) override;
  void on_particles_changed(const std::vector<Index>& old_to_new, std::size_t new_size) override;
  void add_statistics(const System& system, StatisticsMap& out) const override;
  void add_frame_arrays(const System& system, std::vector<ExtensionArray>& out) const override;
  void add_memory_usage(MemoryUsage& out) const override;
  // The per-particle maps and fibres, the disks pending and growing, the records not yet
  // taken, the breaks and the counters; the parameters and the cut schedule come from the
  // scene.
  void save_state(StateWriter& out) const override { fields(out, *this); }
  void load_state(StateReader& in) override {
    fields(in, *this);
    stress_limits_current_ = false;
  }

  // Inserts a disk (metres) at the next topology update, grown over `growth_steps` steps:
  // the call scheduled cuts, cut paths and the viewer's scalpel share. Throws
  // std::invalid_argument for a zero axis, a radius <= 0 or a rigidity outside [0, 1].
  void insert(const FractureDisk& disk, int growth_steps, const std::string& source);
  // The records of the disks that finished growing since the last call, in order.
  std::vector<TearRecord> take_finished();

  // Where each dropped pair was when it broke: the midpoint of its current segment (metres),
  // with the step and the pair's persistent ids, in the order they broke.
  struct Break {
    long step;
    Vec3 midpoint;
    ParticleId a, b;
    bool by_cut = false;  // a scheduled or inserted cut (not a seeded crack) gave it opacity in its last step
    template <class Archive>
    friend void state_fields(Archive& a, Break& b) {
      a(b.step), a(b.midpoint), a(b.a), a(b.b), a(b.by_cut);
    }
  };
  const std::vector<Break>& breaks() const { return breaks_; }

  // The roughness of the tear between the two largest pieces: the RMS distance (in units of
  // the largest kernel support h) of the midpoints of the broken pairs that joined them from
  // their best-fit plane. `count`: how many such pairs (0: the pieces are not apart, and the
  // roughness is 0).
  Real crack_roughness(const System& system, long* count = nullptr) const;

  // The direction a run's tear took: the principal axis of the midpoints of the pairs that
  // broke by seeded cracks or by stretching (a scene's cuts left out, so a notch does not set
  // it). `linearity` is 1 - (second / largest eigenvalue of their scatter): 1 for a straight
  // line of breaks, 0 for a round cloud. Sign: the largest component positive.
  struct CrackDirection {
    Vec3 direction = Vec3::Zero();  // unit; zero with fewer than 2 pairs
    long pairs = 0;
    Real linearity = 0;
  };
  CrackDirection crack_direction() const;

  long disks_inserted() const { return disks_inserted_; }
  std::size_t disks_growing() const { return growing_.size(); }
  Real rigidity(Index particle) const { return rigidity_[particle]; }
  // Live changes (the viewer), from the next step on: one particle's gamma, its strengths
  // (tau, and tau_along and tau_across with it) scaled by `factor`, its beta. Throw
  // std::invalid_argument outside [0, 1] (gamma, beta), for factor <= 0, or for beta where
  // the particle has no fibre. A particle that never tears (tau infinite) still never does.
  void set_rigidity(Index particle, Real gamma);
  void scale_thresholds(Index particle, Real factor);
  void set_penalty(Index particle, Real beta);
  Real threshold(Index particle) const { return threshold_[particle]; }  // +inf: never seeds
  bool has_fibre(Index particle) const { return !fibre_material_.empty() && fibre_material_[particle] >= 0; }
  const Vec3& fibre(Index particle) const { return phi_[particle]; }  // current, unit (world frame)
  Real penalty(Index particle) const { return penalty_[particle]; }
  // The strain rate beta reads: the running mean over the material's rate_time, 1/s.
  Real mean_strain_rate(Index particle) const { return mean_rate_[particle]; }
  // Fraction of its reference pairs a particle has lost (0 for non-elastic particles).
  Real damage(Index particle) const;

 private:
  struct GrowingDisk {
    FractureDisk disk;              // at full radius, metres
    int growth_steps = 6, grown = 0;
    Index source_particle = -1;     // a seeded disk follows its particle (centre offset kept)
    Vec3 offset = Vec3::Zero();
    std::string source;
    // Opacity given so far to each pair, by the pair's persistent ids, sorted.
    std::vector<std::pair<std::pair<ParticleId, ParticleId>, Real>> given;
    long pairs_touched = 0, pairs_broken = 0;
    template <class Archive>
    friend void state_fields(Archive& a, GrowingDisk& d) {
      a(d.disk), a(d.growth_steps), a(d.grown), a(d.source_particle), a(d.offset), a(d.source), a(d.given);
      a(d.pairs_touched), a(d.pairs_broken);
    }
  };
  template <class Archive, class Self>
  static void fields(Archive& a, Self& s) {
    a(s.rigidity_), a(s.threshold_), a(s.fibre_material_), a(s.theta_), a(s.phi_), a(s.penalty_), a(s.tau_along_);
    a(s.tau_across_), a(s.mean_rate_), a(s.opening_until_), a(s.pending_), a(s.growing_), a(s.finished_);
    a(s.breaks_), a(s.disks_inserted_), a(s.any_threshold_), a(s.max_support_);
  }
  void seed_cracks(const System& system);
  Real weakest_strength(Index particle) const;  // tau, or the weaker of tau along and across fibres
  // The elastic slots' stress limits from the weakest strengths (ElasticSolid::set_stress_limits).
  void set_stress_limits();
  // The principal direction (world frame) of the kernel-weighted mean stress over a slot and
  // its pair partners (TearingParams::normal_from_neighbourhood).
  Vec3 neighbourhood_principal_direction(Index slot) const;
  // crack_roughness() given the piece labels (ElasticSolid::piece_labels) already computed.
  Real crack_roughness(const System& system, const std::vector<Index>& label, long* count) const;
  void update_fibres(Real dt);  // the current fibres from this step's rotations (and F), and the mean rates
  const FibreParams* fibres_of(Index particle) const {
    return fibre_material_.empty() || fibre_material_[particle] < 0 ? nullptr : &*fibres_[fibre_material_[particle]];
  }
  // What one disk's growth step finds (one per disk, so disks grow in parallel).
  struct GrowResult {
    std::vector<std::pair<Index, Real>> increments;  // (pair id, opacity increase)
    std::vector<Index> opening;                      // particles it reached
  };
  // Search buffers, one set per thread.
  struct GrowScratch {
    // The hash's particles in the disk's box; the slots among them that can end a crossing pair.
    std::vector<Index> query, accepted;
    // Per slot: the last growth that accepted it, counted in bytes, so all are cleared every
    // 255 growths.
    std::vector<std::uint8_t> slot_stamp;
    std::uint8_t stamp = 0;
  };
  void grow(const System& system, GrowingDisk& d, GrowResult& out, GrowScratch& scratch) const;

  ElasticSolid* elastic_;
  std::vector<std::optional<TearingParams>> params_;  // per material
  std::vector<Real> rigidity_, threshold_;            // per particle, resolved
  // Fibres, per particle (empty when no material has any): the material whose fibre block
  // applies (-1: none), the reference fibre theta, the current phi, beta, and the strengths
  // along and across the fibres.
  std::vector<std::optional<FibreParams>> fibres_;
  std::vector<std::int32_t> fibre_material_;
  std::vector<Vec3> theta_, phi_;
  std::vector<Real> penalty_, tau_along_, tau_across_;
  std::vector<Real> mean_rate_;                       // running mean of the strain rate, 1/s
  std::vector<long> opening_until_;                   // per particle: seeds no crack before this step
  CutSchedule schedule_;
  std::vector<GrowingDisk> pending_;                  // inserted, not yet grown
  std::vector<GrowingDisk> growing_;
  std::vector<TearRecord> finished_;
  std::vector<Break> breaks_;
  long disks_inserted_ = 0;
  bool any_threshold_ = false;
  bool stress_limits_current_ = false;  // the elastic slots' limits are the weakest strengths
  Real max_support_ = 0;  // the largest kernel support of the elastic particles, metres
  // Scratch, kept to avoid allocating every step.
  std::vector<GrowResult> grow_results_;
  std::vector<GrowScratch> grow_scratch_;
  // The crack criterion's candidates this step: slots whose stress bound reaches tau.
  std::vector<Index> candidate_;          // per slot: 1 + its place in candidates_, or 0
  std::vector<Index> candidates_;         // the candidates' slots, ascending
  std::vector<std::uint8_t> seeds_;       // per candidate: it seeds a crack this step
  std::vector<Real> principal_;           // per candidate: its largest principal stress
  std::vector<CrackPlane> plane_;         // per candidate: the plane it would crack on
  std::vector<Index> by_cut_;             // this step: pair ids a cut disk reached, sorted
  std::vector<std::pair<Index, Real>> step_increments_;  // this step: every disk's increments, in disk order
  std::vector<std::size_t> step_first_;   // this step: where each disk's increments start
  std::vector<Index> step_dropped_;       // this step: the pairs dropped, ascending
  std::vector<GrowingDisk> step_still_;   // this step: the disks still growing
};

}  // namespace sph
