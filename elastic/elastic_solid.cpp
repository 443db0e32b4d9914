#include "elastic/elastic_solid.h"

#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <type_traits>

#include "common/kernels.h"
#include "common/simd.h"
#include "elastic/corotated_update.h"
#include "elastic/rotation.h"
#include "elastic/stress_bound.h"
#include "fluids/system.h"

namespace sph {

namespace {
// Eigenvalues of B below this fraction of the largest count as zero in the pseudo-inverse
// (a single-layer sheet has an exact zero across the sheet; an edge particle's weak
// direction would otherwise amplify noise into large forces).
constexpr Real kCorrectionRankTolerance = 1e-3;
// Once a particle has lost reference pairs (tearing), its correction is bounded: eigenvalues
// of B (about 1 in a full neighbourhood) count as at least this much, so |L| <= 1 / floor. A
// torn neighbourhood's B has weak directions that a plain inverse would amplify into forces
// beyond the explicit limit (measured: the 24k tear blew up without the bound).
constexpr Real kDamagedCorrectionFloor = 0.5;
}  // namespace

ElasticSolid::ElasticSolid(const System& system, std::vector<std::optional<ElasticParams>> params,
                           const std::vector<std::int32_t>& body_of, const std::vector<Real>& spacing_of)
    : params_(std::move(params)) {
  const ParticleSet& p = system.particles();
  const Real scale = system.sim_scale();
  slot_of_.assign(p.size(), -1);
  std::vector<std::int32_t> group;
  std::vector<ParticleId> ids;
  std::vector<Vec3> reference;  // X, metres (kept in kinematics_)
  int cap = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& e = params_[p.material[i]];
    if (!e) continue;
    slot_of_[i] = static_cast<Index>(particle_.size());
    particle_.push_back(static_cast<Index>(i));
    material_.push_back(p.material[i]);
    reference.push_back(p.position[i] * scale);
    volume_.push_back(p.mass[i] / e->density);
    mass_.push_back(p.mass[i]);
    support_.push_back(spacing_of.empty() ? system.smoothing_radius()
                                          : e->kernel_support * spacing_of[i] * scale);
    group.push_back(body_of.empty() ? 0 : body_of[i]);
    ids.push_back(p.id[i]);
    // One cap for the whole scene: the largest asked for ("all" wins).
    cap = (cap == 0 || e->neighbour_cap == 0) ? 0 : std::max(cap, e->neighbour_cap);
  }
  // Pairs within the smaller support of their two ends (bodies have one spacing, so within
  // a body it is the particle's own unless materials of different supports share it).
  const Real largest_support = support_.empty() ? 0 : *std::max_element(support_.begin(), support_.end());
  pairs_ = build_reference_pairs(reference, group, ids, largest_support, std::max(cap, 0), support_);
  find_common_support();
  const std::size_t n = particle_.size();
  kinematics_.assign(n, SlotKinematics{Vec4::Zero(), Vec4::Zero(), Vec4::Zero()});
  for (std::size_t s = 0; s < n; ++s) kinematics_[s].X << reference[s], 0;
  rotation_.assign(n, Mat3::Identity());
  stress_.assign(n, Mat3::Zero());
  force_terms_.assign(n, SlotForceTerms{Mat3::Zero(), Mat3::Zero(), 0, 0});
  damping_power_.assign(n, 0);
  strain_rate_.assign(n, 0);
  for (const auto& e : params_)
    if (e && e->hourglass > 0) any_hourglass_ = true;
  compute_kernel_data();
  find_common_volume();
  refresh_all_entries();
  compute_corrections();
  overstretched_.assign(n, 0);
  forget_break_bounds();
  reference_pair_count_.resize(n);
  for (std::size_t s = 0; s < n; ++s) reference_pair_count_[s] = static_cast<std::uint16_t>(pair_count(static_cast<Index>(s)));
  // Each material's explicit limit at the finest spacing among its particles: their body's
  // lattice spacing, or without one the cube root of the rest volume.
  std::vector<Real> finest(params_.size(), std::numeric_limits<Real>::infinity());
  for (std::size_t s = 0; s < n; ++s) {
    const Index i = particle_[s];
    const Real dx = spacing_of.empty() ? std::cbrt(volume_[s]) : spacing_of[i] * scale;
    finest[material_[s]] = std::min(finest[material_[s]], dx);
  }
  for (std::size_t m = 0; m < params_.size(); ++m) {
    if (!params_[m] || !std::isfinite(finest[m])) continue;
    const Real dt = params_[m]->stable_dt(finest[m]);
    if (dt < stable_step_.dt) stable_step_ = StepLimit{dt, "elastic material " + system.materials()[m].name};
  }
}

void ElasticSolid::compute_kernel_data() {
  pair_dw_.resize(pairs_.pairs.size());
  pair_hourglass_.resize(pairs_.pairs.size());
  visibility_.clear();  // (allocated by the first change_visibility)
  for (std::size_t k = 0; k < pairs_.pairs.size(); ++k) compute_pair_kernel_data(k);
}

// The kernel of pair k at its reference distance, lengthened by the visibility (paper eq. 1:
// r_ij = |X_ij| + A_ij h); the gradient keeps the direction of X_ji. W itself is not kept
// (pair_kernel computes it again where the entries are refreshed: 8 bytes a pair less).
void ElasticSolid::compute_pair_kernel_data(std::size_t k) {
  const Index a = pairs_.pairs[k].a, b = pairs_.pairs[k].b;
  const Vec3 X = reference_position(b) - reference_position(a);
  const Real r = X.norm();
  const Real h = pair_support(static_cast<Index>(k));
  const Real r_seen = r + visibility(static_cast<Index>(k)) * h;
  const CubicSplineKernel kernel(h);
  const Real w = kernel.value(r_seen);
  pair_dw_[k] = r > 0 ? kernel.gradient(X, r_seen).dot(X) / (r * r) : 0;  // W'(r_seen) / r
  pair_hourglass_[k] = r > 0 ? w / (r * r) : 0;                            // W / |X_ji|^2
}

Real ElasticSolid::pair_kernel(Index k) const {
  if (!pair_alive(k)) return 0;  // torn
  const Index a = pairs_.pairs[k].a, b = pairs_.pairs[k].b;
  const Real r = (reference_position(b) - reference_position(a)).norm();
  const Real h = pair_support(k);
  return CubicSplineKernel(h).value(r + visibility(k) * h);  // as compute_pair_kernel_data
}

void ElasticSolid::refresh_entries(Index s) {
  for (std::uint32_t k = pairs_.offset[s]; k < pairs_.end[s]; ++k) {
    const Index pk = pairs_.pair_ids[k], t = pairs_.other_slot[k];
    entry_weight_[k] = mass_[t] * pair_kernel(pk);
    entry_gradient_[k] = volume_[t] * pair_dw_[pk];
    if (!entry_volume_.empty()) entry_volume_[k] = pairs_.pairs[pk].a == s ? volume_[t] : -volume_[t];
  }
}

void ElasticSolid::refresh_all_entries() {
  const std::size_t entries = pairs_.pair_ids.size();
  entry_weight_.resize(entries);
  entry_gradient_.resize(entries);
  if (common_volume_ > 0) std::vector<Real>().swap(entry_volume_);
  else entry_volume_.resize(entries);
  const Index n = static_cast<Index>(pairs_.slots());
#pragma omp parallel for schedule(static)
  for (Index s = 0; s < n; ++s) refresh_entries(s);
}

void ElasticSolid::load_state(StateReader& in) {
  fields(in, *this);
  find_common_support();
  find_common_volume();
  refresh_all_entries();
  forget_break_bounds();
}

// L_i = (sum_j V_j grad_i W_ij X_ji^T)^-1 (NOTES.md; our addition to Becker), a
// pseudo-inverse where singular. With grad_i W_ij = (W'/r) (X_i - X_j) the sum is the
// symmetric B = -sum_j V_j (W'/r) X_ji X_ji^T.
void ElasticSolid::compute_corrections() {
  const Index n = static_cast<Index>(particle_.size());
  correction_.assign(n, Mat3::Identity());
  reference_projector_.assign(n, Mat3::Zero());
#pragma omp parallel for schedule(dynamic, 256)
  for (Index s = 0; s < n; ++s) compute_correction(s);
}

void ElasticSolid::compute_correction(Index s) {
  Mat3 B = Mat3::Zero();
  for (std::uint32_t k = pairs_.offset[s]; k < pairs_.end[s]; ++k) {
    const Index pk = pairs_.pair_ids[k], t = pairs_.other_slot[k];
    const Vec3 X = reference_position(t) - reference_position(s);
    B -= (volume_[t] * pair_dw_[pk]) * X * X.transpose();
  }
  if (!params_of(s).kernel_correction) {
    correction_[s] = Mat3::Identity();
    reference_projector_[s] = B;  // with L = I
    return;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> eig(B);
  const Vec3 lambda = eig.eigenvalues();
  const Real largest = lambda.cwiseAbs().maxCoeff();
  const bool damaged = !reference_pair_count_.empty() && pair_count(s) < reference_pair_count_[s];
  Mat3 inverse = Mat3::Zero();
  for (int c = 0; c < 3; ++c)
    if (largest > 0 && lambda[c] > kCorrectionRankTolerance * largest) {
      const Real l = damaged ? std::max(lambda[c], kDamagedCorrectionFloor) : lambda[c];
      inverse += (1 / l) * eig.eigenvectors().col(c) * eig.eigenvectors().col(c).transpose();
    }
  correction_[s] = inverse;
  reference_projector_[s] = B * inverse.transpose();
}

// One sweep over slot s's pairs gathers the moment matrix A_i = sum_j m_j W_ij x_ji X_ji^T
// (Becker 2009 eq. 5) and the sums C_x = sum_j V_j (W'/r) x_ji X_ji^T, C_v likewise with
// v_ji, from which corotated::corotated_state forms the gradients; and, where tearing asks
// (kCheck), whether a pair is longer than the break length.
template <ElasticSolid::BreakCheck kCheck>
void ElasticSolid::gather_pairs(Index s, const std::vector<SlotKinematics>& kin, PairSums& sums) const {
  // References, not copies: copies went through the stack in halves, and reading them back
  // whole stalled store forwarding (a quarter of the samples of this function).
  const Vec4 &xi = kin[s].x, &vi = kin[s].v, &Xi = kin[s].X;
  // The columns of A, C_x and C_v as separate registers: zeroing whole Mat43s compiled to
  // three rep stos, an eighth of this function's time.
  Vec4 a0 = Vec4::Zero(), a1 = Vec4::Zero(), a2 = Vec4::Zero();
  Vec4 cx0 = Vec4::Zero(), cx1 = Vec4::Zero(), cx2 = Vec4::Zero();
  Vec4 cv0 = Vec4::Zero(), cv1 = Vec4::Zero(), cv2 = Vec4::Zero();
  sums.overstretched = false;
  for (std::uint32_t k = pairs_.offset[s]; k < pairs_.end[s]; ++k) {
    const Index t = pairs_.other_slot[k];
    const SlotKinematics& other = kin[t];
    const Vec4 X = other.X - Xi;
    const Vec4 xm = entry_weight_[k] * (other.x - xi);
    const Real c = entry_gradient_[k];
    const Vec4 xc = c * (other.x - xi), vc = c * (other.v - vi);
    if constexpr (kCheck == BreakCheck::kPerPair) {
      const Real limit = break_length_ * std::min(support_[s], support_[t]);
      if ((other.x - xi).squaredNorm() > limit * limit) sums.overstretched = true;
    }
    a0 += X[0] * xm, a1 += X[1] * xm, a2 += X[2] * xm;
    cx0 += X[0] * xc, cx1 += X[1] * xc, cx2 += X[2] * xc;
    cv0 += X[0] * vc, cv1 += X[1] * vc, cv2 += X[2] * vc;
  }
  sums.A[0] = a0, sums.A[1] = a1, sums.A[2] = a2;
  sums.Cx[0] = cx0, sums.Cx[1] = cx1, sums.Cx[2] = cx2;
  sums.Cv[0] = cv0, sums.Cv[1] = cv1, sums.Cv[2] = cv2;
}

// The check against one limit runs outside the sweep (update_state: overstretched_now, on
// the group's slots just swept, whose partners' positions are still in cache): in the sweep,
// whose nine sums hold nine of the sixteen vector registers, the check's running maximum
// went to the stack, each pair waited for the last one's store to come back, and GCC built
// the sums in a stack copy (the sweep 30% slower than without the check).
void ElasticSolid::gather(Index s, const std::vector<SlotKinematics>& kin, PairSums& sums) const {
  if (break_length_ > 0 && !(common_support_ > 0)) {
    gather_pairs<BreakCheck::kPerPair>(s, kin, sums);
    return;
  }
  gather_pairs<BreakCheck::kNone>(s, kin, sums);
}

// Per axis, the largest squared separation (one multiply and one max a pair, where each
// pair's squared length would ask for a horizontal sum): every pair's squared length is at
// most the three summed, and only where that bound comes near the limit (or is NaN) are the
// pairs measured one by one. A pair reaches 2.5 supports (Tearing::kBreakLength) only near a
// break, while the bound stays under 3 supports squared for the undeformed lists.
bool ElasticSolid::any_pair_longer(Index s, const std::vector<SlotKinematics>& kin, Real limit, Real* bound_out) const {
  const Vec4& xi = kin[s].x;
  const Real limit2 = limit * limit;
  // (Two running maxima, pairs taken two at a time: one waited on each max before it.)
  Vec4 even = Vec4::Zero(), odd = Vec4::Zero();
  const auto squares = [&](std::uint32_t k) {
    const Vec4 d = kin[pairs_.other_slot[k]].x - xi;
    return Vec4(d.cwiseProduct(d));
  };
  std::uint32_t k = pairs_.offset[s];
  const std::uint32_t end = pairs_.end[s];
  for (; k + 1 < end; k += 2) {
    even = even.cwiseMax(squares(k));
    odd = odd.cwiseMax(squares(k + 1));
  }
  if (k < end) even = even.cwiseMax(squares(k));
  const Vec4 bound = even.cwiseMax(odd);
  const Real bound2 = (bound[0] + bound[1]) + bound[2];
  if (bound_out) *bound_out = bound2;
  if (bound2 <= limit2 * (1 - 1e-12)) return false;
  Real longest2 = 0;  // the longest pair's squared length (a NaN length is passed over)
  for (std::uint32_t j = pairs_.offset[s]; j < end; ++j)
    longest2 = std::max(longest2, (kin[pairs_.other_slot[j]].x - xi).squaredNorm());
  return longest2 > limit2;
}

// Each pair's length changes by at most twice the largest move of any slot in each step,
// |x_ji(t)| <= |x_ji(t0)| + |d_j| + |d_i|, so a slot whose pairs were all well short of the
// break length need not be measured again until the slots have travelled half the shortfall
// (the measurement, any_pair_longer, took 0.1 ms a step in the 24k tear). The flags are those
// that measuring every slot every step gives.
bool ElasticSolid::overstretched_now(Index s, Real travel, long& measured) {
  if (travel <= break_deadline_[s]) return false;  // (never where travel is not finite)
  ++measured;
  const Real limit = break_length_ * common_support_;
  Real bound2 = std::numeric_limits<Real>::infinity();
  const bool over = any_pair_longer(s, kinematics_, limit, &bound2);
  // (1e-9 of the limit for the rounding of the bound; 1e-15 of the travel for the sums'.)
  const Real shortfall = limit * (1 - 1e-9) - std::sqrt(bound2);
  break_deadline_[s] = shortfall > 0 && std::isfinite(travel) ? travel + 0.5 * shortfall - 1e-15 * travel
                                                              : -std::numeric_limits<Real>::infinity();
  return over;
}

// The visibility's first allocation took 3.5 ms at 2 threads in the 24k tear (2 MB of fresh
// pages, in the step of the first tear): made here, it falls at the scene's build.
void ElasticSolid::set_break_length(Real length) {
  break_length_ = length;
  if (length > 0 && visibility_.empty()) visibility_.assign(pairs_.pairs.size(), 0);
  forget_break_bounds();
}

void ElasticSolid::forget_break_bounds() {
  travel_ = 0;
  break_deadline_.assign(break_length_ > 0 && common_support_ > 0 ? particle_.size() : 0,
                         -std::numeric_limits<Real>::infinity());
}

void ElasticSolid::find_common_support() {
  common_support_ = support_.empty() ? 0 : support_[0];
  for (Real h : support_)
    if (h != common_support_) common_support_ = 0;
}

void ElasticSolid::find_common_volume() {
  common_volume_ = volume_.empty() || !(volume_[0] > 0) ? 0 : volume_[0];
  for (Real v : volume_)
    if (v != common_volume_) common_volume_ = 0;
  first_forward_.assign(common_volume_ > 0 ? particle_.size() : 0, 0);
  // Pairs are built with a < b and ordered by (a, b), and lists by pair id, so each list
  // comes in those two parts; should one not, the general sweep runs.
  for (std::size_t s = 0; s < first_forward_.size(); ++s)
    if (!find_first_forward(static_cast<Index>(s))) {
      common_volume_ = 0;
      std::vector<std::uint32_t>().swap(first_forward_);
    }
}

bool ElasticSolid::find_first_forward(Index s) {
  std::uint32_t k = pairs_.offset[s];
  while (k < pairs_.end[s] && pairs_.other_slot[k] < s) ++k;
  first_forward_[s] = k;
  for (; k < pairs_.end[s]; ++k)
    if (!(pairs_.other_slot[k] > s)) return false;
  return true;
}

namespace {
// The lanes of a corotated::M3<T> from padded columns: columns[l][c] is lane l's column c.
template <class T>
corotated::M3<T> packed_columns(const Vec4* const* columns) {
  corotated::M3<T> out;
#if defined(__AVX2__)
  if constexpr (std::is_same_v<T, lanes::Lanes>) {
    for (int c = 0; c < 3; ++c) {
      __m256d rows[4];
      simd::transpose4(_mm256_loadu_pd(columns[0][c].data()), _mm256_loadu_pd(columns[1][c].data()),
                       _mm256_loadu_pd(columns[2][c].data()), _mm256_loadu_pd(columns[3][c].data()), rows);
      for (int r = 0; r < 3; ++r) out(r, c) = lanes::Lanes(rows[r]);
    }
    return out;
  }
#endif
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = columns[0][c][r];
  return out;
}
// The lanes of a corotated::M3<T> from Mat3s (matrices[l], lane l's): the matrix itself, or
// its transpose.
template <class T>
corotated::M3<T> packed_matrices(const Mat3* const* matrices, bool transpose) {
  corotated::M3<T> out;
  // A Mat3 stores entry (r, c) at 3 c + r: entry k of the storage is (k % 3, k / 3) of the
  // matrix, (k / 3, k % 3) of its transpose.
  auto at = [&](int k) -> T& { return transpose ? out(k / 3, k % 3) : out(k % 3, k / 3); };
#if defined(__AVX2__)
  if constexpr (std::is_same_v<T, lanes::Lanes>) {
    for (int k = 0; k < 8; k += 4) {
      __m256d entries[4];
      simd::transpose4(_mm256_loadu_pd(matrices[0]->data() + k), _mm256_loadu_pd(matrices[1]->data() + k),
                       _mm256_loadu_pd(matrices[2]->data() + k), _mm256_loadu_pd(matrices[3]->data() + k), entries);
      for (int e = 0; e < 4; ++e) at(k + e) = lanes::Lanes(entries[e]);
    }
    at(8) = lanes::Lanes(_mm256_setr_pd(matrices[0]->data()[8], matrices[1]->data()[8], matrices[2]->data()[8],
                                        matrices[3]->data()[8]));
    return out;
  }
#endif
  for (int k = 0; k < 9; ++k) at(k) = matrices[0]->data()[k];
  return out;
}
// The entries of m, lane by lane: out[l](r, c).
template <class T>
void unpacked_lanes(const corotated::M3<T>& m, Mat3* out) {
  alignas(32) Real lane_values[4];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      lanes::store(m(r, c), lane_values);
      for (int l = 0; l < lanes::width(T()); ++l) out[l](r, c) = lane_values[l];
    }
}
}  // namespace

// The state of the group's slots at the positions and velocities of `kin` (metres, m/s),
// each lane one slot (the last slot repeated past `count`).
template <class T>
ElasticSolid::GroupState<T> ElasticSolid::evaluate(const SlotGroup& group, const std::vector<SlotKinematics>& kin) const {
  constexpr int W = lanes::width(T());
  GroupState<T> out;
  PairSums sums[W];
  Index slot[W];
  const Vec4 *A_columns[W], *Cx_columns[W], *Cv_columns[W];
  const Mat3 *rotation[W], *correction[W], *projector[W];
  for (int l = 0; l < W; ++l) {
    slot[l] = group.slot[std::min(l, group.count - 1)];
    gather(slot[l], kin, sums[l]);
    out.overstretched[l] = sums[l].overstretched;
    A_columns[l] = sums[l].A, Cx_columns[l] = sums[l].Cx, Cv_columns[l] = sums[l].Cv;
    rotation[l] = &rotation_[slot[l]], correction[l] = &correction_[slot[l]];
    projector[l] = &reference_projector_[slot[l]];
  }
  const corotated::M3<T> A = packed_columns<T>(A_columns);
  const corotated::RotationSteps<T> rot =
      corotated::newton_rotation(A, packed_matrices<T>(rotation, true), kRotationIterations);
  out.RT = rot.RT;
  if (lanes::any(rot.svd_needed)) {  // rare: lane by lane
    Mat3 RT[W];
    unpacked_lanes(rot.RT, RT);
    const Mat3* fixed[W];
    for (int l = 0; l < W; ++l) {
      out.used_svd[l] = lanes::lane(rot.svd_needed, l);
      if (out.used_svd[l]) {
        Mat3 Al;
        Al << sums[l].A[0].template head<3>(), sums[l].A[1].template head<3>(), sums[l].A[2].template head<3>();
        RT[l] = svd_rotation(Al).transpose();
      }
      fixed[l] = &RT[l];
    }
    out.RT = packed_matrices<T>(fixed, false);
  }
  const ElasticParams* params[W];
  for (int l = 0; l < W; ++l) params[l] = &params_of(slot[l]);
  // (The hourglass spring is read every step: the viewer may change E.)
  auto hourglass_k = [&](int l) { return params[l]->hourglass * params[l]->youngs_modulus; };
  // (In registers: lanes::from_values.)
  const corotated::Material<T> material{lanes::from_values<T>([&](int l) { return params[l]->lame_lambda(); }),
                                        lanes::from_values<T>([&](int l) { return params[l]->lame_mu(); }),
                                        lanes::from_values<T>([&](int l) { return params[l]->damping_time; }),
                                        lanes::from_values<T>(hourglass_k),
                                        lanes::from_values<T>([&](int l) { return volume_[slot[l]]; })};
  corotated::corotated_state(out.RT, packed_columns<T>(Cx_columns), packed_columns<T>(Cv_columns),
                             packed_matrices<T>(correction, false), packed_matrices<T>(projector, false), material,
                             out.state);
  for (int l = 0; l < W; ++l) out.hourglass_k[l] = hourglass_k(l), out.damping_time[l] = params[l]->damping_time;
  return out;
}

Real ElasticSolid::present_elastic_energy(const System& system) const {
  const ParticleSet& p = system.particles();
  const Index n = static_cast<Index>(particle_.size());
  std::vector<SlotKinematics> kin(kinematics_);
  for (Index s = 0; s < n; ++s) {
    kin[s].x << p.position[particle_[s]] * system.sim_scale(), 0;
    kin[s].v << p.velocity_eval[particle_[s]], 0;
  }
  std::vector<Real> energy(n);
  const Index groups = (n + kLanes - 1) / kLanes;
#pragma omp parallel for schedule(dynamic, 32)
  for (Index g = 0; g < groups; ++g) {
    const SlotGroup group = slot_group(g);
    const GroupState<Wide> st = evaluate<Wide>(group, kin);
    alignas(32) Real lane_energy[4];
    lanes::store(st.state.energy, lane_energy);
    for (int l = 0; l < group.count; ++l) energy[group.slot[l]] = lane_energy[l];
  }
  return sum_in_particle_order(energy);
}

// Serial, in particle order (as the system's statistics sum): the same bits at any thread
// count, and whatever order the slots have.
Real ElasticSolid::sum_in_particle_order(const std::vector<Real>& per_slot) const {
  Real sum = 0;
  for (Index s : slot_of_)
    if (s >= 0) sum += per_slot[s];
  return sum;
}

void ElasticSolid::add_memory_usage(MemoryUsage& out) const {
  // Per pair: the pair, its kernel data and its visibility.
  out.add("elastic.pairs", pairs_.pairs);
  out.add("elastic.pair_kernel_data", pair_dw_);
  out.add("elastic.pair_kernel_data", pair_hourglass_);
  out.add("elastic.visibility", visibility_);
  // Per list entry (each pair twice): the lists and what the sweeps read.
  out.add("elastic.pair_lists", pairs_.offset);
  out.add("elastic.pair_lists", pairs_.end);
  out.add("elastic.pair_lists", pairs_.pair_ids);
  out.add("elastic.pair_lists", pairs_.other_slot);
  out.add("elastic.pair_lists", first_forward_);
  out.add("elastic.entry_kernel_data", entry_weight_);
  out.add("elastic.entry_kernel_data", entry_gradient_);
  out.add("elastic.entry_kernel_data", entry_volume_);
  out.add("elastic.pair_forces", pair_force_);
  // Per slot.
  out.add("elastic.slots", particle_);
  out.add("elastic.slots", slot_of_);
  out.add("elastic.slots", material_);
  out.add("elastic.slots", volume_);
  out.add("elastic.slots", mass_);
  out.add("elastic.slots", support_);
  out.add("elastic.slots", reference_pair_count_);
  out.add("elastic.slots", overstretched_);
  out.add("elastic.slots", stress_limit_);
  out.add("elastic.slots", over_limit_);
  out.add("elastic.positions", kinematics_);
  out.add("elastic.reference_matrices", correction_);
  out.add("elastic.reference_matrices", reference_projector_);
  out.add("elastic.state_matrices", rotation_);
  out.add("elastic.state_matrices", stress_);
  out.add("elastic.state_matrices", deformation_);
  out.add("elastic.force_inputs", force_terms_);
  out.add("elastic.slots", damping_power_);
  out.add("elastic.slots", strain_rate_);
}

void ElasticSolid::set_stress_limits(std::vector<Real> limits) {
  if (limits.size() != particle_.size())
    throw std::invalid_argument("ElasticSolid::set_stress_limits: " + std::to_string(limits.size()) +
                                " limits for " + std::to_string(particle_.size()) + " slots");
  stress_limit_ = std::move(limits);
  over_limit_.assign(particle_.size(), 0);
  over_limit_count_ = 0;
}

namespace {
// travel_ after a step whose largest move of a slot is sqrt(moved2), rounded up so that the
// sum bounds the exact one (1e-12 for the move's rounding, 1e-15 for the sum's).
Real travel_after(Real travel, Real moved2) { return (travel + std::sqrt(moved2) * (1 + 1e-12)) * (1 + 1e-15); }
}  // namespace

void ElasticSolid::update_state(System& system) {
  const ParticleSet& p = system.particles();
  const Real scale = system.sim_scale();
  const Index n = static_cast<Index>(particle_.size());
  long fallbacks = 0, over_limit = 0, measured = 0;
  const bool limits = !stress_limit_.empty();
  // Static: every step a thread evaluates the same slots, so the ~400 bytes of state each
  // slot writes stay in that core's cache instead of moving between cores (slots cost about
  // the same, so nothing is lost to balance; docs/performance.md, "Static schedules"). Four
  // consecutive slots at a time (kLanes) share one pass of the state update. One team for
  // both loops (a team costs more to wake than a barrier to pass).
  const Index groups = (n + kLanes - 1) / kLanes;
  // The break check against one limit (overstretched_now), with the largest move of a slot.
  const bool common_break = break_length_ > 0 && common_support_ > 0;
  if (common_break && break_deadline_.size() != static_cast<std::size_t>(n)) forget_break_bounds();
  Real moved2 = 0;
#pragma omp parallel
  {
    // Positions (metres) and velocities gathered into slot order, padded to four lanes so
    // that the pair sweeps below run on whole AVX registers.
#pragma omp for schedule(static) reduction(max : moved2)
    for (Index s = 0; s < n; ++s) {
      const Index i = particle_[s];
      // (In three lanes: a Vec4 built on the stack and read back whole stalled store forwarding.)
      const Vec3 x = p.position[i] * scale;
      if (common_break) {  // (only the break check reads the move)
        const Real d2 = (x - kinematics_[s].x.head<3>()).squaredNorm();
        moved2 = std::max(moved2, d2 == d2 ? d2 : std::numeric_limits<Real>::infinity());  // (NaN: no bound)
      }
      kinematics_[s].x.head<3>() = x;
      kinematics_[s].x[3] = 0;
      kinematics_[s].v << p.velocity_eval[i], 0;
    }  // (implicit barrier: a slot's pairs read the others' kinematics)
    const Real travel = travel_after(travel_, moved2);
#pragma omp for schedule(static) reduction(+ : fallbacks, over_limit, measured)
    for (Index g = 0; g < groups; ++g) {
      const SlotGroup group = slot_group(g);
      const GroupState<Wide> st = evaluate<Wide>(group, kinematics_);
      store(group, st);
      for (int l = 0; l < group.count; ++l) {
        if (st.used_svd[l]) ++fallbacks;
        if (common_break) {
          overstretched_[group.slot[l]] = overstretched_now(group.slot[l], travel, measured);
        } else if (break_length_ > 0) {
          ++measured;
          overstretched_[group.slot[l]] = st.overstretched[l];
        }
      }
      if (limits) {
        // (Lanes past count: the last slot.)
        const Wide limit =
            lanes::from_values<Wide>([&](int l) { return stress_limit_[group.slot[std::min(l, group.count - 1)]]; });
        const auto over = gershgorin_stress_bound<Wide>(st.state.stress) > limit;
        for (int l = 0; l < group.count; ++l) {
          const bool o = lanes::lane(over, l);
          over_limit_[group.slot[l]] = o;
          over_limit += o;
        }
      }
    }
  }
  travel_ = travel_after(travel_, moved2);  // (as each thread found it)
  svd_fallbacks_ += fallbacks;
  break_measurements_ = measured;
  over_limit_count_ = over_limit;
  dissipated_ += sum_in_particle_order(damping_power_) * system.dt();
}

namespace {
// body(s) for each s, ascending, with flags[s] != 0, eight flags at a time (few slots are
// flagged: a byte at a time, the 24k tear's scan of its slots took 0.015 ms a step).
template <class Body>
void for_each_flagged(const std::vector<std::uint8_t>& flags, Body&& body) {
  const std::size_t n = flags.size();
  std::size_t s = 0;
  for (; s + 8 <= n; s += 8) {
    std::uint64_t eight;
    std::memcpy(&eight, &flags[s], sizeof eight);
    if (eight == 0) continue;
    for (std::size_t k = s; k < s + 8; ++k)
      if (flags[k]) body(k);
  }
  for (; s < n; ++s)
    if (flags[s]) body(s);
}
}  // namespace

void ElasticSolid::slots_over_stress_limit(std::vector<Index>& out) const {
  for_each_flagged(over_limit_, [&](std::size_t s) { out.push_back(static_cast<Index>(s)); });
}

std::vector<Index> ElasticSolid::overstretched_pairs() const {
  std::vector<Index> out;
  if (!(break_length_ > 0)) return out;
  for_each_flagged(overstretched_, [&](std::size_t s) {
    for (std::uint32_t k = pairs_.offset[s]; k < pairs_.end[s]; ++k) {
      const Index pk = pairs_.pair_ids[k], t = pairs_.other_slot[k];
      if (pairs_.pairs[pk].a != static_cast<Index>(s)) continue;  // once, from its first end (both ends flag it)
      const Real limit = break_length_ * std::min(support_[s], support_[t]);
      if ((kinematics_[t].x - kinematics_[s].x).squaredNorm() > limit * limit) out.push_back(pk);
    }
  });
  std::sort(out.begin(), out.end());
  return out;
}

void ElasticSolid::set_youngs_modulus(std::int32_t material, Real youngs_modulus) {
  if (!material_params(material)) throw std::invalid_argument("set_youngs_modulus: material is not elastic");
  if (!(youngs_modulus > 0) || !std::isfinite(youngs_modulus))
    throw std::invalid_argument("set_youngs_modulus: E must be > 0");
  params_[material]->youngs_modulus = youngs_modulus;
}

// One slot alone (its bits are those it gets in a group of four: each lane computes alone).
void ElasticSolid::refresh_slot(Index s) { store(SlotGroup{{s}, 1}, evaluate<Real>(SlotGroup{{s}, 1}, kinematics_)); }

// (Warm-started from the rotation the step found, Newton's iteration stops at once: the
// strain of the step's stress, to round-off.)
Mat3 ElasticSolid::strain(Index slot) const {
  Mat3 out;
  unpacked_lanes(evaluate<Real>(SlotGroup{{slot}, 1}, kinematics_).state.strain, &out);
  return out;
}

ElasticSolid::SlotGroup ElasticSolid::slot_group(Index g) const {
  SlotGroup group;
  const Index first = g * kLanes, n = static_cast<Index>(particle_.size());
  group.count = static_cast<int>(std::min<Index>(kLanes, n - first));
  for (int l = 0; l < group.count; ++l) group.slot[l] = first + l;
  return group;
}

namespace {
// Lane l of m's entries, row by row, into out[l][0 .. 9): R^T row by row is R column by
// column, as a Mat3 stores it, and a symmetric matrix reads the same either way.
template <class T>
void scatter_rows(const corotated::M3<T>& m, Real* const* out, int count) {
#if defined(__AVX2__)
  if constexpr (std::is_same_v<T, lanes::Lanes>) {
    if (count == 4) {  // entries 0-3 and 4-7 by two transposes, then entry 8
      for (int block = 0; block < 2; ++block) {
        const int k = 4 * block;
        __m256d c[4];
        simd::transpose4(m.m[k / 3][k % 3].v, m.m[(k + 1) / 3][(k + 1) % 3].v, m.m[(k + 2) / 3][(k + 2) % 3].v,
                         m.m[(k + 3) / 3][(k + 3) % 3].v, c);
        for (int l = 0; l < 4; ++l) _mm256_storeu_pd(out[l] + k, c[l]);
      }
      alignas(32) Real last[4];
      lanes::store(m.m[2][2], last);
      for (int l = 0; l < 4; ++l) out[l][8] = last[l];
      return;
    }
  }
#endif
  // (Zeroed: with one lane, lanes::store writes only values[0], and GCC cannot see that count
  // is then at most 1.)
  alignas(32) Real values[4] = {};
  for (int k = 0; k < 9; ++k) {
    lanes::store(m.m[k / 3][k % 3], values);
    for (int l = 0; l < count; ++l) out[l][k] = values[l];
  }
}
}  // namespace

template <class T>
void ElasticSolid::store(const SlotGroup& group, const GroupState<T>& st) {
  const int count = group.count;
  Real *rotation[4] = {}, *stress[4] = {}, *Q[4] = {}, *P[4] = {};  // (lanes past count unused)
  for (int l = 0; l < count; ++l) {
    const Index s = group.slot[l];
    rotation[l] = rotation_[s].data(), stress[l] = stress_[s].data();
    Q[l] = force_terms_[s].Q.data(), P[l] = force_terms_[s].P.data();
  }
  scatter_rows(st.RT, rotation, count);  // R^T by rows: R
  scatter_rows(st.state.stress, stress, count);
  scatter_rows(corotated::transposed(st.state.stress_term), Q, count);  // m^T by rows: m, column by column
  scatter_rows(corotated::transposed(st.state.predictor), P, count);
  alignas(32) Real power[4] = {}, rate[4] = {};  // (zeroed as in scatter_rows)
  lanes::store(st.state.damping_power, power);
  lanes::store(st.state.strain_rate, rate);
  for (int l = 0; l < count; ++l) {
    const Index s = group.slot[l];
    force_terms_[s].stiffness = st.hourglass_k[l];
    force_terms_[s].damping = st.hourglass_k[l] * st.damping_time[l];
    damping_power_[s] = power[l];
    strain_rate_[s] = rate[l];
  }
  if (!deformation_.empty()) {
    constexpr int W = lanes::width(T());
    Mat3 grad_u[W];
    unpacked_lanes(st.state.grad_u, grad_u);
    for (int l = 0; l < count; ++l)
      deformation_[group.slot[l]] = rotation_[group.slot[l]] * (Mat3::Identity() + grad_u[l]);
  }
}

std::vector<ElasticSolid::DroppedPair> ElasticSolid::change_visibility(
    const std::vector<std::pair<Index, Real>>& increments, const std::vector<Index>& drop) {
  // Only the pairs named are visited (no sweep over every pair unless one goes).
  if (visibility_.empty() && (!increments.empty() || !drop.empty())) visibility_.assign(pairs_.pairs.size(), 0);
  std::vector<Index> involved;
  involved.reserve(increments.size() + drop.size());
  for (const auto& [k, amount] : increments) {
    if (!(amount > 0)) continue;
    visibility_[k] = std::min<Real>(1, visibility_[k] + amount);
    involved.push_back(k);
  }
  std::vector<Index> dropping(drop);
  for (Index k : involved)
    if (visibility_[k] >= 1) dropping.push_back(k);
  for (Index k : drop) involved.push_back(k);
  if (involved.empty()) return {};
  std::sort(involved.begin(), involved.end());
  involved.erase(std::unique(involved.begin(), involved.end()), involved.end());
  std::sort(dropping.begin(), dropping.end());
  dropping.erase(std::unique(dropping.begin(), dropping.end()), dropping.end());

  std::vector<DroppedPair> dropped;
  dropped.reserve(dropping.size());
  std::vector<Index> touched_slots;
  touched_slots.reserve(2 * involved.size());
  for (Index k : involved) {
    if (std::binary_search(dropping.begin(), dropping.end(), k)) dropped.push_back({k, pairs_.pairs[k].a, pairs_.pairs[k].b});
    else compute_pair_kernel_data(k);
    touched_slots.push_back(pairs_.pairs[k].a);
    touched_slots.push_back(pairs_.pairs[k].b);
  }
  if (!dropped.empty()) {
    // A dropped pair keeps its id and its entry (visibility 1 marks it gone) until a
    // renumbering compacts the pair arrays; only the per-slot lists lose it now, which keeps
    // every slot's summation order and saves moving every pair's data each step.
    for (const DroppedPair& d : dropped) {
      visibility_[d.id] = 1;
      pair_dw_[d.id] = pair_hourglass_[d.id] = 0;
    }
    broken_pairs_ += static_cast<long>(dropped.size());
    dead_pairs_ += static_cast<long>(dropped.size());
  }
  std::sort(touched_slots.begin(), touched_slots.end());
  touched_slots.erase(std::unique(touched_slots.begin(), touched_slots.end()), touched_slots.end());
  // Each slot writes only its own list, entries, correction and state, and each step reads
  // only the slot's own results of the ones before: one pass, in any order. A slot costs
  // about 1 us (an eigensolver and the slot's state), so a team pays from about 50 on: the
  // 24k tear refreshes some 200 a step. (The dropped pairs' ends are among them; their lists
  // shortened in this pass, not in one of their own before it: 0.025 ms a step in the tear.)
  const Index touched = static_cast<Index>(touched_slots.size());
#pragma omp parallel for schedule(dynamic, 8) if (touched > 48)
  for (Index k = 0; k < touched; ++k) {
    if (!dropping.empty()) remove_dropped_entries(touched_slots[k], dropping);
    refresh_entries(touched_slots[k]);
    compute_correction(touched_slots[k]);
    refresh_slot(touched_slots[k]);
  }
  return dropped;
}

// Slot s's list without the dropped pairs (ids ascending), shortened in place: the other
// slots' lists and every entry's position stay as they are. Its entries' kernel data are left
// to refresh_entries(s).
void ElasticSolid::remove_dropped_entries(Index s, const std::vector<Index>& dropped) {
  std::uint32_t w = pairs_.offset[s];
  for (std::uint32_t k = pairs_.offset[s]; k < pairs_.end[s]; ++k) {
    const Index id = pairs_.pair_ids[k];
    if (std::binary_search(dropped.begin(), dropped.end(), id)) continue;
    pairs_.pair_ids[w] = id;
    pairs_.other_slot[w] = pairs_.other_slot[k];
    ++w;
  }
  if (w == pairs_.end[s]) return;
  pairs_.end[s] = w;
  if (!first_forward_.empty()) find_first_forward(s);  // (removing entries keeps the order)
}

#if defined(__AVX2__)
namespace {
// The sums of v[0 .. 4), one per lane, each in the order of Eigen's sum over a Vec4,
// (v0 + v2) + (v1 + v3), so that both paths give the same bits.
inline __m256d horizontal_sums(const __m256d* v) {
  const __m256d ac = _mm256_add_pd(_mm256_permute2f128_pd(v[0], v[2], 0x20), _mm256_permute2f128_pd(v[0], v[2], 0x31));
  const __m256d bd = _mm256_add_pd(_mm256_permute2f128_pd(v[1], v[3], 0x20), _mm256_permute2f128_pd(v[1], v[3], 0x31));
  return _mm256_hadd_pd(ac, bd);  // (a0 + a2) + (a1 + a3), (b..), (c..), (d..)
}
inline __m256d lane_broadcast(__m256d v, int l) {
  switch (l) {
    case 0: return _mm256_permute4x64_pd(v, 0x00);
    case 1: return _mm256_permute4x64_pd(v, 0x55);
    case 2: return _mm256_permute4x64_pd(v, 0xaa);
    default: return _mm256_permute4x64_pd(v, 0xff);
  }
}
// m X = (m_0 X_0 + m_1 X_1) + m_2 X_2 for the columns of m (a Mat3's storage, each column
// read as four lanes: the fourth is not m's) + n's; lanes 0-2 as with padded columns.
inline __m256d summed_times(const Real* m, const Real* n, __m256d X) {
  const __m256d c0 = _mm256_add_pd(_mm256_loadu_pd(m), _mm256_loadu_pd(n));
  const __m256d c1 = _mm256_add_pd(_mm256_loadu_pd(m + 3), _mm256_loadu_pd(n + 3));
  const __m256d c2 = _mm256_add_pd(_mm256_loadu_pd(m + 6), _mm256_loadu_pd(n + 6));
  const __m256d sum = _mm256_add_pd(_mm256_mul_pd(c0, lane_broadcast(X, 0)), _mm256_mul_pd(c1, lane_broadcast(X, 1)));
  return _mm256_add_pd(sum, _mm256_mul_pd(c2, lane_broadcast(X, 2)));
}
}  // namespace

// pair_force of pairs k0 .. k0 + 3, the same operations in the same order, in registers:
// each result stored once (through Eigen it went out by way of the stack, a store and two
// reloads per pair), and the two sums over a vector (|x|^2 and error . x) and the division
// taken for the four pairs at once (one pair at a time, the hourglass term's chain of
// dependent operations left it waiting on the divider).
template <bool kHourglass>
inline void ElasticSolid::four_pair_forces(Index k0, Real* out) const {
  __m256d force[4], x[4], squares[4], products[4];
  for (int l = 0; l < 4; ++l) {
    const Index k = k0 + l, a = pairs_.pairs[k].a, b = pairs_.pairs[k].b;
    const SlotKinematics &ka = kinematics_[a], &kb = kinematics_[b];
    const SlotForceTerms &fa = force_terms_[a], &fb = force_terms_[b];
    const __m256d X = _mm256_sub_pd(_mm256_load_pd(kb.X.data()), _mm256_load_pd(ka.X.data()));
    force[l] = _mm256_mul_pd(_mm256_set1_pd(-pair_dw_[k]), summed_times(fa.Q.data(), fb.Q.data(), X));
    if constexpr (kHourglass) {
      x[l] = _mm256_sub_pd(_mm256_load_pd(kb.x.data()), _mm256_load_pd(ka.x.data()));
      const __m256d v = _mm256_sub_pd(_mm256_load_pd(kb.v.data()), _mm256_load_pd(ka.v.data()));
      __m256d error = summed_times(fa.P.data(), fb.P.data(), X);
      error = _mm256_sub_pd(error, _mm256_mul_pd(_mm256_set1_pd(fa.stiffness + fb.stiffness), x[l]));
      error = _mm256_sub_pd(error, _mm256_mul_pd(_mm256_set1_pd(fa.damping + fb.damping), v));
      // Lane 3 is not the error's (summed_times): 0 there, as padded columns gave it, so that
      // error . x sums exactly what it did.
      error = _mm256_blend_pd(error, _mm256_setzero_pd(), 0x8);
      squares[l] = _mm256_mul_pd(x[l], x[l]);
      products[l] = _mm256_mul_pd(error, x[l]);
    }
  }
  if constexpr (kHourglass) {
    const __m256d length2 = horizontal_sums(squares);
    const __m256d half_weight = _mm256_mul_pd(_mm256_set1_pd(0.5), _mm256_loadu_pd(&pair_hourglass_[k0]));
    const __m256d spring = _mm256_div_pd(_mm256_mul_pd(half_weight, horizontal_sums(products)), length2);
    // |x|^2 = 0 (or not finite): no spring, as pair_force leaves it.
    const __m256d stretched = _mm256_cmp_pd(length2, _mm256_setzero_pd(), _CMP_GT_OQ);
    for (int l = 0; l < 4; ++l) {
      const __m256d sprung = _mm256_sub_pd(force[l], _mm256_mul_pd(lane_broadcast(spring, l), x[l]));
      force[l] = _mm256_blendv_pd(force[l], sprung, lane_broadcast(stretched, l));
    }
  }
  // (x0 y0 z0 x1) (y1 z1 x2 y2) (z2 x3 y3 z3): the four forces' padding lanes left out.
  const __m256d& f0 = force[0];
  const __m256d &f1 = force[1], &f2 = force[2], &f3 = force[3];
  _mm256_storeu_pd(out, _mm256_blend_pd(f0, _mm256_permute4x64_pd(f1, 0x00), 0x8));
  _mm256_storeu_pd(out + 4, _mm256_blend_pd(_mm256_permute4x64_pd(f1, _MM_SHUFFLE(0, 0, 2, 1)),
                                            _mm256_permute4x64_pd(f2, _MM_SHUFFLE(1, 0, 0, 0)), 0xC));
  _mm256_storeu_pd(out + 8, _mm256_blend_pd(_mm256_permute4x64_pd(f2, 0xAA),
                                            _mm256_permute4x64_pd(f3, _MM_SHUFFLE(2, 1, 0, 0)), 0xE));
}

#endif

// The force of pair k = (a, b) on its first end a per unit of V_a V_b (the second end takes
// its negative), from this step's stress terms and predictors, written to out: the pairs
// past the last block of four (four_pair_forces), and every pair without AVX2.
//
// f_a = -V_a sum_b V_b (W'/r) (Q_a + Q_b) X_ba, Q = R sigma L: minus the gradient of
// sum_k V_k eps_k : sigma_k / 2 with the rotations held (Becker eqs. 10-11), gathered over
// the symmetric pairs; the pair's two terms are exact negatives of each other.
//
// Then Ganzenmuller 2015 eq. 19: the error of predicting x_ba from each end's deformation
// gradient, along the pair, pushed back by a spring scaled like E. Its rate (the same
// prediction for velocities) is damped with the material's damping time, so hourglass modes,
// which have no strain rate, are damped too. With P = F + t_d R grad v and k = hourglass E,
// the spring is the sum over both ends of k (P X_ba - x_ba - t_d v_ba) . d along
// d = x_ba / |x_ba|: one dot with x_ba over |x_ba|^2 once the ends' errors are summed, their k
// already in the stored k P.
//
// A torn pair is in neither end's list, so its entry is never read: it is computed like the
// others rather than tested for.
inline void ElasticSolid::pair_force(Index k, Vec4& out) const {
  const Index a = pairs_.pairs[k].a, b = pairs_.pairs[k].b;
  const SlotKinematics &ka = kinematics_[a], &kb = kinematics_[b];
  const SlotForceTerms &fa = force_terms_[a], &fb = force_terms_[b];
  const Vec4 X = kb.X - ka.X;
  // Padded with a zero row, so that the sums over four lanes are those of four_pair_forces.
  Mat43 Q = Mat43::Zero();
  Q.topRows<3>() = fa.Q + fb.Q;
  out = -pair_dw_[k] * (Q.col(0) * X[0] + Q.col(1) * X[1] + Q.col(2) * X[2]);
  if (!any_hourglass_) return;
  const Vec4 x = kb.x - ka.x;
  const Real length2 = x.squaredNorm();
  if (!(length2 > 0)) return;
  const Vec4 v = kb.v - ka.v;
  Mat43 P = Mat43::Zero();
  P.topRows<3>() = fa.P + fb.P;
  const Vec4 error = P.col(0) * X[0] + P.col(1) * X[1] + P.col(2) * X[2] - (fa.stiffness + fb.stiffness) * x -
                     (fa.damping + fb.damping) * v;
  out -= (0.5 * pair_hourglass_[k] * error.dot(x) / length2) * x;
}

void ElasticSolid::accumulate_forces(System& system) {
  ParticleSet& p = system.particles();
  const Index n = static_cast<Index>(particle_.size());
  const Index pairs = static_cast<Index>(pairs_.pairs.size());
  pair_force_.resize(3 * static_cast<std::size_t>(pairs) + 1, 0);
  // Each pair's force once, then each slot gathers its pairs' in list order (the same bits
  // at any thread count): half the work of forming every pair's terms from both ends.
#pragma omp parallel
  {
#if defined(__AVX2__)
    // Blocks of four pairs, the last few one by one (the same bits either way: the
    // golden records of the elastic scenes hold).
    const Index blocks = pairs / 4;
#pragma omp for schedule(static)
    for (Index q = 0; q < blocks; ++q) {
      if (any_hourglass_) four_pair_forces<true>(4 * q, &pair_force_[12 * q]);
      else four_pair_forces<false>(4 * q, &pair_force_[12 * q]);
    }
    const Index first_single = 4 * blocks;
#else
    const Index first_single = 0;
#endif
#pragma omp for schedule(static)
    for (Index k = first_single; k < pairs; ++k) {
      Vec4 f;
      pair_force(k, f);
      Eigen::Map<Vec3> out(&pair_force_[3 * static_cast<std::size_t>(k)]);
      out = f.head<3>();
    }
    // (With one volume, the same doubles in the same order: -V, then +V from first_forward_.)
    const Real V = common_volume_;
#pragma omp for schedule(static)  // the slots update_state gave this thread
    for (Index s = 0; s < n; ++s) {
      // A pair's x y z and, in the fourth lane, the next pair's x (the array has one entry
      // more), which the sum carries along and drops: one load and one multiply-add per pair.
      const auto f = [&](std::uint32_t k) {
        return Vec4(Eigen::Map<const Vec4>(&pair_force_[3 * static_cast<std::size_t>(pairs_.pair_ids[k])]));
      };
      Vec4 force = Vec4::Zero();
      if (V > 0) {
        const std::uint32_t split = first_forward_[s];
        for (std::uint32_t k = pairs_.offset[s]; k < split; ++k) force += (-V) * f(k);
        for (std::uint32_t k = split; k < pairs_.end[s]; ++k) force += V * f(k);
      } else {
        for (std::uint32_t k = pairs_.offset[s]; k < pairs_.end[s]; ++k) force += entry_volume_[k] * f(k);
      }
      p.acceleration[particle_[s]] += (volume_[s] / mass_[s]) * force.head<3>();
    }
  }
}

// Slots keep their order (that of their particles when the solid was made): the reference
// neighbourhoods never change, so that order keeps its locality whatever the system's
// renumbering does to the particles'. A renumbering that keeps every slot's particle (the
// spatial sort) then only remaps slots to particles: renumbering the slots' arrays, pairs and
// lists to follow it took about 9.5 ms each time at 2 threads in the 24k tear (most of it in
// first touches of freshly allocated arrays). The arrays are compacted only when particles go
// or when more than a sixteenth of the pairs are torn.
void ElasticSolid::on_particles_changed(const std::vector<Index>& old_to_new, std::size_t new_size) {
  const Index n = static_cast<Index>(particle_.size());
  auto new_particle = [&](Index s) {
    return particle_[s] < static_cast<Index>(old_to_new.size()) ? old_to_new[particle_[s]] : -1;
  };
  bool removed = false;
  for (Index s = 0; s < n && !removed; ++s) removed = new_particle(s) < 0;
  if (!removed && dead_pairs_ * 16 <= static_cast<long>(pairs_.pairs.size())) {
    for (Index s = 0; s < n; ++s) particle_[s] = new_particle(s);
    slot_of_.assign(new_size, -1);
    for (Index s = 0; s < n; ++s) slot_of_[particle_[s]] = s;
    return;
  }
  // Surviving slots, in their order.
  std::vector<std::pair<Index, Index>> kept;  // (new particle, old slot)
  for (Index s = 0; s < n; ++s) {
    const Index np = new_particle(s);
    if (np >= 0) kept.emplace_back(np, s);
  }
  std::vector<Index> new_slot(n, -1);
  for (std::size_t k = 0; k < kept.size(); ++k) new_slot[kept[k].second] = static_cast<Index>(k);

  auto permute = [&](auto& v) {
    std::remove_reference_t<decltype(v)> out(kept.size());
    for (std::size_t k = 0; k < kept.size(); ++k) out[k] = v[kept[k].second];
    v.swap(out);
  };
  permute(material_);
  permute(kinematics_);
  permute(volume_);
  permute(mass_);
  permute(support_);
  find_common_support();
  permute(correction_);
  permute(reference_projector_);
  permute(rotation_);
  permute(stress_);
  permute(force_terms_);
  permute(damping_power_);
  permute(strain_rate_);
  permute(reference_pair_count_);
  permute(overstretched_);
  if (!deformation_.empty()) permute(deformation_);
  stress_limit_.clear(), over_limit_.clear(), over_limit_count_ = 0;  // (the owner sets them again)
  particle_.resize(kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k) particle_[k] = kept[k].first;
  slot_of_.assign(new_size, -1);
  for (std::size_t k = 0; k < kept.size(); ++k) slot_of_[particle_[k]] = static_cast<Index>(k);

  // Pairs keep their ids (and so every particle's summation order) unless an end is gone.
  std::vector<ElasticPair> pairs;
  std::vector<Real> dw, hg, vis;
  pairs.reserve(pairs_.pairs.size());
  for (std::size_t k = 0; k < pairs_.pairs.size(); ++k) {
    const Index a = new_slot[pairs_.pairs[k].a], b = new_slot[pairs_.pairs[k].b];
    if (a < 0 || b < 0 || !pair_alive(static_cast<Index>(k))) continue;  // an end drained, or torn
    pairs.push_back({a, b});
    dw.push_back(pair_dw_[k]);
    hg.push_back(pair_hourglass_[k]);
    if (!visibility_.empty()) vis.push_back(visibility_[k]);
  }
  pairs_.pairs.swap(pairs);
  pair_dw_.swap(dw);
  pair_hourglass_.swap(hg);
  visibility_.swap(vis);
  pairs_.rebuild_lists(particle_.size());
  find_common_volume();
  refresh_all_entries();
  dead_pairs_ = 0;
  if (removed) compute_corrections();
  forget_break_bounds();
}

Real ElasticSolid::principal_stress(Index slot, Vec3* direction) const {
  Eigen::SelfAdjointEigenSolver<Mat3> eig(stress_[slot]);
  if (direction) *direction = rotation_[slot] * eig.eigenvectors().col(2);  // eigenvalues ascend
  return eig.eigenvalues()[2];
}

namespace {
// Union-find over the pair graph: each slot's root (the smallest slot of its component).
std::vector<Index> component_roots(const ReferencePairs& pairs, const std::vector<Real>& visibility, std::size_t n) {
  std::vector<Index> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](Index x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t k = 0; k < pairs.pairs.size(); ++k) {
    if (!visibility.empty() && visibility[k] >= 1) continue;  // torn (empty: none is)
    const Index a = find(pairs.pairs[k].a), b = find(pairs.pairs[k].b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
  for (std::size_t s = 0; s < n; ++s) parent[s] = find(static_cast<Index>(s));
  return parent;
}
}  // namespace

long ElasticSolid::pieces() const {
  const std::size_t n = particle_.size();
  const std::vector<Index> root = component_roots(pairs_, visibility_, n);
  std::vector<int> size(n, 0);
  for (std::size_t s = 0; s < n; ++s) ++size[root[s]];
  long count = 0;
  for (std::size_t s = 0; s < n; ++s)
    if (size[s] >= 2) ++count;
  return count;
}

std::vector<Index> ElasticSolid::piece_labels() const {
  const std::size_t n = particle_.size();
  const std::vector<Index> root = component_roots(pairs_, visibility_, n);
  std::vector<Index> size(n, 0);
  for (std::size_t s = 0; s < n; ++s) ++size[root[s]];
  std::vector<Index> roots;
  for (std::size_t s = 0; s < n; ++s)
    if (root[s] == static_cast<Index>(s) && size[s] >= 2) roots.push_back(static_cast<Index>(s));
  std::stable_sort(roots.begin(), roots.end(), [&](Index a, Index b) { return size[a] > size[b]; });
  std::vector<Index> rank(n, -1);
  for (std::size_t k = 0; k < roots.size(); ++k) rank[roots[k]] = static_cast<Index>(k);
  std::vector<Index> label(n);
  for (std::size_t s = 0; s < n; ++s) label[s] = rank[root[s]];
  return label;
}

void ElasticSolid::add_statistics(const System& system, StatisticsMap& out) const {
  out["elastic_energy"] = present_elastic_energy(system);
  out["dissipated"] += dissipated_;
  out["pieces"] = static_cast<double>(pieces());
  out["elastic_pairs"] = static_cast<double>(live_pairs());
  out["broken_pairs"] = static_cast<double>(broken_pairs_);
  out["svd_fallbacks"] = static_cast<double>(svd_fallbacks_);
}

void ElasticSolid::add_frame_arrays(const System& system, std::vector<ExtensionArray>& out) const {
  const std::size_t n = system.particles().size();
  ExtensionArray diag{"stress_diagonal", 3, std::vector<double>(3 * n, 0.0)};   // xx, yy, zz
  ExtensionArray shear{"stress_shear", 3, std::vector<double>(3 * n, 0.0)};     // yz, xz, xy
  ExtensionArray principal{"principal_stress", 1, std::vector<double>(n, 0.0)};
  ExtensionArray direction{"principal_direction", 3, std::vector<double>(3 * n, 0.0)};
  ExtensionArray rate{"strain_rate", 1, std::vector<double>(n, 0.0)};
  for (std::size_t s = 0; s < particle_.size(); ++s) {
    const Index i = particle_[s];
    // Stress in the world frame: R sigma R^T (sigma lives in the corotated frame).
    const Mat3 world = rotation_[s] * stress_[s] * rotation_[s].transpose();
    for (int c = 0; c < 3; ++c) diag.values[3 * i + c] = world(c, c);
    shear.values[3 * i + 0] = world(1, 2);
    shear.values[3 * i + 1] = world(0, 2);
    shear.values[3 * i + 2] = world(0, 1);
    Vec3 d;
    principal.values[i] = principal_stress(static_cast<Index>(s), &d);
    for (int c = 0; c < 3; ++c) direction.values[3 * i + c] = d[c];
    rate.values[i] = strain_rate_[s];
  }
  out.push_back(std::move(diag));
  out.push_back(std::move(shear));
  out.push_back(std::move(principal));
  out.push_back(std::move(direction));
  out.push_back(std::move(rate));
}

}  // namespace sph
