// The elastic material in the unified step: Becker, Ihmsen, Teschner 2009, "Corotated SPH
// for deformable solids", with symmetric reference pairs, optional kernel-gradient
// correction, Kelvin-Voigt damping and hourglass stabilisation (Ganzenmuller 2015).
//
// Notation (NOTES.md): X reference positions, x current ones (metres), x_ji = x_j - x_i,
// V_j = m_j / rho_0 rest volumes, W the cubic spline of support h evaluated at the
// reference distance |X_ji|, L_i the kernel-gradient correction (identity when off).
#pragma once

#include <algorithm>
#include <limits>
#include <optional>
#include <vector>

#include "elastic/corotated_update.h"
#include "elastic/elastic_material.h"
#include "elastic/padded_matrix.h"
#include "elastic/reference_pairs.h"
#include "fluids/extension.h"

namespace sph {

// What the pair sweeps read of a slot and of each of its partners, kept together so that a
// partner's values come in two cache lines (the force loop's pair loop: 4.8 -> 3.8 ms at 1
// thread, measured with separate arrays against one record; docs/performance.md).
struct SlotKinematics {
  Vec4 X, x, v;  // reference position, and this step's position (metres) and velocity, padded
};
// Unpadded (160 bytes, not 208): the force sweep reads each column as four lanes, the
// fourth being the next column's first entry (or, after P's last, the stiffness), and keeps
// that lane out of what it sums.
struct SlotForceTerms {
  Mat3 Q;  // R sigma L
  // k P, P = R (I + grad u + t_d grad v): the deformation gradient F = R (I + grad u) and,
  // times the damping time, the velocity gradient; the hourglass term predicts x_ji + t_d v_ji
  // with it. k = hourglass E, the slot's spring (Pa).
  Mat3 P;
  Real stiffness, damping;  // k and k t_d, from the parameters at each update
};
template <class Archive>
void state_fields(Archive& a, SlotKinematics& k) {
  a(k.X), a(k.x), a(k.v);
}
template <class Archive>
void state_fields(Archive& a, SlotForceTerms& f) {
  a(f.Q), a(f.P), a(f.stiffness), a(f.damping);
}

class ElasticSolid : public Extension {
 public:
  // params[m]: the parameters of material m when it is elastic. body_of: per particle, the
  // body it was filled from (reference pairs never join two bodies); spacing_of: its body's
  // particle spacing (scene units), which sets its kernel support. Empty: one body, and the
  // support is the system's h.
  ElasticSolid(const System& system, std::vector<std::optional<ElasticParams>> params,
               const std::vector<std::int32_t>& body_of = {}, const std::vector<Real>& spacing_of = {});

  std::string name() const override { return "elastic"; }
  void update_state(System& system) override;
  void accumulate_forces(System& system) override;
  // The smallest of the materials' limits at their particles' spacings (ElasticParams::stable_dt).
  const StepLimit& stable_step(const System&) const override { return stable_step_; }
  void on_particles_changed(const std::vector<Index>& old_to_new, std::size_t new_size) override;
  void add_statistics(const System& system, StatisticsMap& out) const override;
  void add_frame_arrays(const System& system, std::vector<ExtensionArray>& out) const override;
  void add_memory_usage(MemoryUsage& out) const override;
  // Every array below but the materials' parameters (fixed by the scene).
  void save_state(StateWriter& out) const override { fields(out, *this); }
  void load_state(StateReader& in) override;

  // --- state, per elastic slot (in the order of their particles when the solid was made) ---
  std::size_t slots() const { return particle_.size(); }
  Index particle(Index slot) const { return particle_[slot]; }
  Index slot_of(Index particle) const { return slot_of_[particle]; }  // -1: not elastic
  const ReferencePairs& pairs() const { return pairs_; }
  Vec3 reference_position(Index slot) const { return kinematics_[slot].X.head<3>(); }  // metres
  const Mat3& rotation(Index slot) const { return rotation_[slot]; }
  // Corotated frame, at this step's positions: evaluated afresh for the slot (no step reads
  // the strain, only the stress it gives, so no array holds it).
  Mat3 strain(Index slot) const;
  const Mat3& stress(Index slot) const { return stress_[slot]; }   // corotated frame, Pa (damping included)
  const Mat3& correction(Index slot) const { return correction_[slot]; }
  Real strain_rate(Index slot) const { return strain_rate_[slot]; }  // |sym grad v|, 1/s
  // Largest principal stress (Pa) and its unit direction in the current frame (R applied).
  Real principal_stress(Index slot, Vec3* direction = nullptr) const;

  // J: sum V_i eps_i : C : eps_i / 2 at the particles' present positions (after a step: the
  // time of the kinetic energy), without changing any state. Written to stats.csv.
  Real present_elastic_energy(const System& system) const;
  Real dissipated() const { return dissipated_; }  // J: work of the damping stress so far
  long svd_fallbacks() const { return svd_fallbacks_; }
  // Connected components of at least two particles in the pair graph.
  long pieces() const;
  // Per slot, its piece: 0 the largest, 1 the next (ties: the one holding the smaller slot),
  // ...; -1 for a particle with no pairs left.
  std::vector<Index> piece_labels() const;

  // --- topology, as the tearing subsystem (fracture/) changes it ---
  // Visibility A of pair k in [0, 1] (paper eq. 1): 0 sees fully, and the kernel reads the
  // lengthened reference distance |X_ji| + A h.
  Real visibility(Index pair) const { return visibility_.empty() ? 0 : visibility_[pair]; }
  Real pair_support(Index pair) const {  // h of the pair's kernel, metres
    return std::min(support_[pairs_.pairs[pair].a], support_[pairs_.pairs[pair].b]);
  }
  Real pair_kernel(Index pair) const;  // W(|X_ji| + A h); 0 once torn
  Real support(Index slot) const { return support_[slot]; }
  Real mass(Index slot) const { return mass_[slot]; }
  Vec3 current_position(Index slot) const { return kinematics_[slot].x.head<3>(); }  // metres, this step
  int pair_count(Index slot) const { return static_cast<int>(pairs_.end[slot] - pairs_.offset[slot]); }
  int reference_pair_count(Index slot) const { return reference_pair_count_[slot]; }
  long broken_pairs() const { return broken_pairs_; }  // pairs dropped so far
  // Pairs still joining their ends. A dropped pair keeps its id (visibility 1, in no slot's
  // list) until a renumbering of the particles compacts the pair arrays (one that removes
  // particles, or that finds more than a sixteenth of the pairs dropped).
  long live_pairs() const { return static_cast<long>(pairs_.pairs.size()) - dead_pairs_; }
  bool pair_alive(Index pair) const { return visibility(pair) < 1; }
  // Pairs stretched past `length` kernel supports (the smaller of their two ends') are
  // reported by overstretched_pairs(), found by update_state (0: off). A solid that can
  // tear holds its pairs' visibility from then on (else from the first change_visibility).
  void set_break_length(Real length);
  // The live pairs, ascending, longer than the break length at this step's positions.
  std::vector<Index> overstretched_pairs() const;
  // How many slots the last update_state measured for the break check (the others' pairs
  // were shown short by how little the slots had moved since; see overstretched_now).
  long break_measurements() const { return break_measurements_; }
  // Stress limits per slot (tearing's thresholds, Pa; +inf: none): from then on each
  // update_state flags the slots whose Gershgorin bound on the largest principal stress
  // (gershgorin_stress_bound of stress(s)) exceeds their limit, in the pass that computes the
  // stress, so that the crack criterion need not read every slot's stress again. A
  // renumbering that removes slots clears the limits (has_stress_limits() turns false).
  void set_stress_limits(std::vector<Real> limits);
  bool has_stress_limits() const { return !stress_limit_.empty(); }
  long over_stress_limit_count() const { return over_limit_count_; }  // at the last update_state
  bool over_stress_limit(Index slot) const { return over_limit_[slot] != 0; }
  void slots_over_stress_limit(std::vector<Index>& out) const;  // appended, ascending
  // Keep F = R (I + grad u) per slot from update_state on (fibres that follow material lines).
  void keep_deformation_gradient() { deformation_.assign(particle_.size(), Mat3::Identity()); }
  const Mat3& deformation_gradient(Index slot) const { return deformation_[slot]; }
  // A material's parameters (nullptr: not elastic), and a new Young's modulus for it from
  // the next step on (the viewer's live adjustment; Hooke's law and the hourglass term read
  // E every step). Throws std::invalid_argument for E <= 0 or a material that is not elastic.
  const ElasticParams* material_params(std::int32_t material) const {
    return material >= 0 && static_cast<std::size_t>(material) < params_.size() && params_[material] ? &*params_[material]
                                                                                                   : nullptr;
  }
  void set_youngs_modulus(std::int32_t material, Real youngs_modulus);
  // Raises the visibility of pairs by the given amounts (in the order given, capped at 1),
  // then drops every pair that reached 1 and every pair listed in `drop`. The kernel data of
  // the pairs involved, the corrections of their ends and those ends' stress (what this
  // step's forces read) are recomputed. Pair ids stay as they are until a renumbering of
  // the particles compacts the pair arrays. Returns the pairs dropped (ascending ids).
  struct DroppedPair {
    Index id, a, b;  // pair id; its slots
  };
  std::vector<DroppedPair> change_visibility(const std::vector<std::pair<Index, Real>>& increments,
                                       const std::vector<Index>& drop);

 private:
  // The sums one slot's pair sweep gathers (gather): A, C_x, C_v.
  struct PairSums {
    Vec4 A[3], Cx[3], Cv[3];  // padded columns
    bool overstretched = false;  // a pair longer than the break length
  };
  void gather(Index s, const std::vector<SlotKinematics>& kin, PairSums& sums) const;
  // How gather checks pair lengths: not at all (no break length), against one limit after
  // the sweep (every slot has the same support: any_pair_longer), or pair by pair in it.
  enum class BreakCheck { kNone, kPerPair };
  template <BreakCheck kCheck>
  void gather_pairs(Index s, const std::vector<SlotKinematics>& kin, PairSums& sums) const;
  // Whether a pair of slot s is longer than `limit` (metres) at the positions of `kin`; `bound`
  // gets an upper bound on the square of its longest pair's length.
  bool any_pair_longer(Index s, const std::vector<SlotKinematics>& kin, Real limit, Real* bound = nullptr) const;
  // The break check of update_state where every slot has the same support: any_pair_longer
  // at this step's positions (counted in `measured`), unless `travel` (travel_ with this
  // step's move) shows that no pair of the slot can have reached the break length since it
  // was last measured.
  bool overstretched_now(Index s, Real travel, long& measured);
  void forget_break_bounds();  // every slot measured at the next update_state
  void find_common_support();  // common_support_ from support_
  // common_volume_ from volume_, and where there is one, first_forward_ of every slot.
  void find_common_volume();
  bool find_first_forward(Index s);  // false where slot s's list is not in that order
  // Slots updated together, one per lane of Wide.
#if defined(__AVX2__)
  using Wide = lanes::Lanes;
#else
  using Wide = Real;
#endif
  static constexpr int kLanes = lanes::width(Wide());
  static constexpr int kRotationIterations = 20;
  struct SlotGroup {
    Index slot[4] = {};
    int count = 0;  // slots in use, from lane 0
  };
  SlotGroup slot_group(Index g) const;  // slots g kLanes .. (g + 1) kLanes - 1, those that exist
  template <class T>
  struct GroupState {
    corotated::M3<T> RT;  // R^T
    corotated::State<T> state;
    bool used_svd[4] = {}, overstretched[4] = {};
    Real hourglass_k[4] = {}, damping_time[4] = {};
  };
  // Rotation, gradients, strain, stress and force inputs of the group's slots at the
  // positions and velocities of `kin`, warm-started from rotation_.
  template <class T>
  GroupState<T> evaluate(const SlotGroup& group, const std::vector<SlotKinematics>& kin) const;
  template <class T>
  void store(const SlotGroup& group, const GroupState<T>& st);  // into the state arrays
  // The force of pair k per unit of V_a V_b on its first end a, into out.
  [[gnu::always_inline]] void pair_force(Index k, Vec4& out) const;
#if defined(__AVX2__)
  // Pairs k0 .. k0 + 3, into out[0 .. 12) (x y z of each).
  template <bool kHourglass>
  [[gnu::always_inline]] void four_pair_forces(Index k0, Real* out) const;
#endif
  void compute_kernel_data();
  void compute_pair_kernel_data(std::size_t k);
  void compute_corrections();
  void compute_correction(Index s);
  void remove_dropped_entries(Index s, const std::vector<Index>& dropped);  // ascending pair ids
  void refresh_entries(Index s);  // slot s's entry_* from its pairs' kernel data
  void refresh_all_entries();
  // Stress and what the force sweep reads of slot s, from this step's positions.
  void refresh_slot(Index s);
  const ElasticParams& params_of(Index slot) const { return *params_[material_[slot]]; }
  Real sum_in_particle_order(const std::vector<Real>& per_slot) const;
  template <class Archive, class Self>
  static void fields(Archive& a, Self& s) {
    a(s.pairs_), a(s.pair_dw_), a(s.pair_hourglass_), a(s.visibility_);
    a(s.particle_), a(s.slot_of_), a(s.material_), a(s.kinematics_);
    a(s.volume_), a(s.mass_), a(s.support_), a(s.correction_), a(s.reference_projector_), a(s.rotation_);
    a(s.stress_), a(s.force_terms_), a(s.damping_power_), a(s.strain_rate_);
    a(s.reference_pair_count_), a(s.broken_pairs_), a(s.dead_pairs_), a(s.break_length_), a(s.overstretched_);
    a(s.deformation_), a(s.dissipated_), a(s.svd_fallbacks_), a(s.any_hourglass_);
  }

  std::vector<std::optional<ElasticParams>> params_;  // per material
  ReferencePairs pairs_;
  std::vector<Real> pair_dw_;  // W'(|X_ji|) / |X_ji| per pair (negative)
  std::vector<Real> pair_hourglass_;  // W(|X_ji|) / |X_ji|^2 per pair
  std::vector<Real> visibility_;      // A per pair (paper eq. 1); empty (all 0) until something tears
  // Per list entry (the layout of pairs_.pair_ids), what the pair sweeps of its slot read,
  // so they stream through memory instead of looking pairs up by id: for entry k of slot s,
  // pair p to slot t, m_t W_p and V_t W'_p / r (the products those sweeps form), and V_t
  // signed as the pair's force acts on s (+ where s is the pair's first end). Derived:
  // rebuilt whenever the lists or the kernel data change. (Signing V_t in the force sweep
  // from the other end's slot instead, gathering V_t, made that sweep 7% slower.) Where
  // every slot has the same volume V (common_volume_), entry_volume_ is empty: a slot's list
  // holds first the pairs it is the second end of (-V), then those it is the first end of
  // (+V), and first_forward_ says where the second part starts (8 bytes an entry less).
  std::vector<Real> entry_weight_, entry_gradient_, entry_volume_;
  std::vector<std::uint32_t> first_forward_;
  // Scratch of accumulate_forces: pair_force(k) per pair, x y z at 3 k (unpadded: 8 bytes a
  // pair less to write and read again than Vec4s).
  std::vector<Real> pair_force_;

  std::vector<Index> particle_;       // slot -> particle index
  std::vector<Index> slot_of_;        // particle index -> slot or -1
  std::vector<std::int32_t> material_;  // material index of each slot
  std::vector<SlotKinematics> kinematics_;  // X, and x (metres) and v of this step
  std::vector<Real> volume_;          // V = m / rho_0
  Real common_volume_ = 0;            // the volume of every slot, where they share one (else 0)
  std::vector<Real> mass_;
  std::vector<Real> support_;         // kernel support radius, metres
  Real common_support_ = 0;           // the support of every slot, where they share one (else 0)
  std::vector<Mat3> correction_;      // L
  std::vector<Mat3> reference_projector_;  // B L^T, B = sum_j V_j grad_i W_ij X_ji^T (the identity when L = B^-1)
  std::vector<Mat3> rotation_;        // R (also the warm start of the next step)
  std::vector<Mat3> stress_;
  std::vector<SlotForceTerms> force_terms_;  // what a pair's force reads of each end
  std::vector<Real> damping_power_;   // V sigma_damping : d eps/dt
  std::vector<Real> strain_rate_;
  std::vector<std::uint16_t> reference_pair_count_;  // pairs each slot had at the start
  long broken_pairs_ = 0;
  long dead_pairs_ = 0;                // dropped pairs still in the pair arrays
  Real break_length_ = 0;              // in kernel supports; 0: not checked
  std::vector<std::uint8_t> overstretched_;  // per slot, from the last update_state
  // The break check's bound on how far pairs have stretched since they were measured. travel_:
  // the largest distance any slot moved in each update_state (from the last one's positions),
  // summed and rounded up; no pair's length has changed since by more than twice the travel
  // added. break_deadline_, per slot: the travel up to which its pairs cannot reach the break
  // length (-inf: measure). Derived: reset on loading, on compaction and with a new length.
  Real travel_ = 0;
  long break_measurements_ = 0;
  std::vector<Real> break_deadline_;
  std::vector<Real> stress_limit_;           // per slot; empty: no flags (set_stress_limits)
  std::vector<std::uint8_t> over_limit_;     // per slot, from the last update_state
  long over_limit_count_ = 0;
  std::vector<Mat3> deformation_;      // F per slot, when keep_deformation_gradient() was called
  Real dissipated_ = 0;
  long svd_fallbacks_ = 0;
  bool any_hourglass_ = false;
  StepLimit stable_step_;  // fixed by the reference state
};

}  // namespace sph
