#include "fracture/tearing.h"

#include <omp.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "common/kernels.h"
#include "fluids/system.h"
#include "fracture/crack_criterion.h"

namespace sph {

namespace {
constexpr Real kNever = std::numeric_limits<Real>::infinity();
// Below this many elastic particles a pass runs on one thread: waking the team costs more.
constexpr Index kParallelSlots = 2048;
// Below this many crack candidates the criterion's exact passes run on one thread.
constexpr Index kParallelCandidates = 256;

std::pair<ParticleId, ParticleId> pair_key(ParticleId a, ParticleId b) { return {std::min(a, b), std::max(a, b)}; }
}  // namespace

Tearing::Tearing(ElasticSolid& elastic, const System& system, std::vector<std::optional<TearingParams>> params,
                 ParticleMaps maps, CutSchedule schedule, std::vector<std::optional<FibreParams>> fibres)
    : elastic_(&elastic), params_(std::move(params)), fibres_(std::move(fibres)), schedule_(std::move(schedule)) {
  const ParticleSet& p = system.particles();
  const std::size_t n = p.size();
  rigidity_.assign(n, 1);
  threshold_.assign(n, kNever);
  opening_until_.assign(n, 0);
  auto given = [](const std::vector<Real>& v, std::size_t i) { return i < v.size() && std::isfinite(v[i]); };
  bool any_fibres = false, any_deformation = false, any_surface = false;
  for (const auto& f : fibres_)
    if (f) {
      any_fibres = true;
      any_deformation = any_deformation || f->update == FibreParams::Update::Deformation;
      any_surface = any_surface || f->field == FibreParams::Field::SurfaceTangent;
    }
  std::vector<Vec3> surface_normal;  // per slot, for surface_tangent fields
  if (any_surface) {
    std::vector<Vec3> x(elastic.slots());
    std::vector<Real> h(elastic.slots());
    for (std::size_t s = 0; s < x.size(); ++s)
      x[s] = elastic.reference_position(static_cast<Index>(s)), h[s] = elastic.support(static_cast<Index>(s));
    surface_normal = surface_normals(x, h, elastic.pairs());
  }
  if (any_fibres) {
    fibre_material_.assign(n, -1);
    theta_.assign(n, Vec3::Zero());
    phi_.assign(n, Vec3::Zero());
    penalty_.assign(n, 1);
    mean_rate_.assign(n, 0);
    tau_along_.assign(n, kNever);
    tau_across_.assign(n, kNever);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (elastic.slot_of(static_cast<Index>(i)) < 0) continue;
    const std::size_t m = static_cast<std::size_t>(p.material[i]);
    if (m < params_.size() && params_[m]) {
      rigidity_[i] = params_[m]->rigidity;
      threshold_[i] = params_[m]->threshold;
    }
    if (given(maps.rigidity, i)) rigidity_[i] = maps.rigidity[i];
    if (given(maps.threshold, i)) threshold_[i] = maps.threshold[i];
    if (std::isfinite(threshold_[i])) any_threshold_ = true;
    if (m >= fibres_.size() || !fibres_[m]) continue;
    const FibreParams& f = *fibres_[m];
    fibre_material_[i] = static_cast<std::int32_t>(m);
    const bool mapped = i < maps.fibre.size() && maps.fibre[i].allFinite() && maps.fibre[i].norm() > 0;
    theta_[i] = mapped ? Vec3(maps.fibre[i].normalized())
             : f.field == FibreParams::Field::SurfaceTangent
                 ? surface_tangent_fibre(f.direction, surface_normal[elastic.slot_of(static_cast<Index>(i))])
                 : fibre_direction(f, p.position[i]);
    phi_[i] = theta_[i];
    penalty_[i] = given(maps.penalty, i) ? maps.penalty[i] : f.penalty;
    tau_along_[i] = f.tau_along.value_or(threshold_[i]);
    tau_across_[i] = f.tau_across.value_or(threshold_[i]);
    if (std::isfinite(std::min(tau_along_[i], tau_across_[i]))) any_threshold_ = true;
  }
  if (any_deformation) elastic.keep_deformation_gradient();
  elastic.set_break_length(kBreakLength);
  for (std::size_t s = 0; s < elastic.slots(); ++s) max_support_ = std::max(max_support_, elastic.support(static_cast<Index>(s)));
}

void Tearing::update_fibres(Real dt) {
  const ElasticSolid& e = *elastic_;
  const Index n = static_cast<Index>(e.slots());
#pragma omp parallel for schedule(static) if (n > kParallelSlots)
  for (Index s = 0; s < n; ++s) {
    const Index i = e.particle(s);
    const FibreParams* f = fibres_of(i);
    if (!f) continue;
    const Mat3& F = f->update == FibreParams::Update::Deformation ? e.deformation_gradient(s) : e.rotation(s);
    phi_[i] = update_fibre(f->update, e.rotation(s), F, theta_[i], phi_[i]);
    mean_rate_[i] = average_strain_rate(mean_rate_[i], e.strain_rate(s), dt, f->rate_time);
  }
}

void Tearing::insert(const FractureDisk& disk, int growth_steps, const std::string& source) {
  if (!(disk.axis.norm() > 0) || !disk.centre.allFinite() || !(disk.radius > 0) || !std::isfinite(disk.radius) ||
      !(disk.rigidity >= 0 && disk.rigidity <= 1))
    throw std::invalid_argument("Tearing::insert: a disk needs a nonzero axis, a finite centre, a radius > 0 and a "
                                "rigidity in [0, 1]");
  GrowingDisk d;
  d.disk = disk;
  d.disk.axis = disk.axis.normalized();
  d.growth_steps = std::max(1, growth_steps);
  d.source = source;
  pending_.push_back(std::move(d));
  ++disks_inserted_;
}

void Tearing::set_rigidity(Index i, Real gamma) {
  if (!(gamma >= 0 && gamma <= 1)) throw std::invalid_argument("Tearing::set_rigidity: gamma outside [0, 1]");
  rigidity_.at(i) = gamma;
}

void Tearing::scale_thresholds(Index i, Real factor) {
  if (!(factor > 0) || !std::isfinite(factor)) throw std::invalid_argument("Tearing::scale_thresholds: factor must be > 0");
  threshold_.at(i) *= factor;
  if (fibres_of(i)) tau_along_[i] *= factor, tau_across_[i] *= factor;
  stress_limits_current_ = false;
}

Real Tearing::weakest_strength(Index i) const {
  // With fibres, the weaker of the two strengths bounds where a crack can start.
  return fibres_of(i) ? std::min(tau_along_[i], tau_across_[i]) : threshold_[i];
}

void Tearing::set_stress_limits() {
  ElasticSolid& e = *elastic_;
  std::vector<Real> limit(e.slots());
  for (std::size_t s = 0; s < limit.size(); ++s) {
    const Real weakest = weakest_strength(e.particle(static_cast<Index>(s)));
    limit[s] = std::isfinite(weakest) ? weakest : std::numeric_limits<Real>::infinity();
  }
  e.set_stress_limits(std::move(limit));
  stress_limits_current_ = true;
}

void Tearing::set_penalty(Index i, Real beta) {
  if (!(beta >= 0 && beta <= 1)) throw std::invalid_argument("Tearing::set_penalty: beta outside [0, 1]");
  if (!has_fibre(i)) throw std::invalid_argument("Tearing::set_penalty: the particle has no fibre");
  penalty_[i] = beta;
}

std::vector<TearRecord> Tearing::take_finished() {
  std::vector<TearRecord> out;
  out.swap(finished_);
  return out;
}

Real Tearing::damage(Index particle) const {
  const Index s = elastic_->slot_of(particle);
  if (s < 0 || elastic_->reference_pair_count(s) == 0) return 0;
  return 1 - static_cast<Real>(elastic_->pair_count(s)) / elastic_->reference_pair_count(s);
}

// Paper section 3.1.2. Only local maxima of v / tau seed (ties to the smaller id), so a
// stress concentration opens one crack rather than one per overloaded particle in a step;
// a particle whose crack is still growing (it seeded it, or the disk has reached one of its
// pairs) seeds none, so a crack runs from its tip instead of sprouting beside itself.
void Tearing::seed_cracks(const System& system) {
  const ElasticSolid& e = *elastic_;
  const ParticleSet& p = system.particles();
  const Index n = static_cast<Index>(e.slots());
  const long step = system.step_count();
  const ReferencePairs& pairs = e.pairs();
  // The candidates: slots whose stress bound exceeds their weakest strength, but for those
  // whose crack is still opening. The elastic state update flags them as it computes the
  // stress once the slots' limits are set (set_stress_limits, after the first step and after
  // any change of a strength or of the slots); until then, a pass over every slot's stress.
  // (Only the last step's candidates are marked: zeroing those alone spares a pass over
  // every slot.)
  if (candidate_.size() != static_cast<std::size_t>(n)) candidate_.assign(n, 0);
  else
    for (Index s : candidates_) candidate_[s] = 0;
  candidates_.clear();
  if (stress_limits_current_ && e.has_stress_limits()) {
    if (e.over_stress_limit_count() > 0) {
      e.slots_over_stress_limit(candidates_);
      candidates_.erase(std::remove_if(candidates_.begin(), candidates_.end(),
                                       [&](Index s) { return opening_until_[e.particle(s)] > step; }),
                        candidates_.end());
    }
  } else {
#pragma omp parallel for schedule(static) if (n > kParallelSlots)
    for (Index s = 0; s < n; ++s) {
      const Index i = e.particle(s);
      const Real weakest = weakest_strength(i);
      if (!std::isfinite(weakest) || opening_until_[i] > step) continue;
      if (principal_stress_bound(e.stress(s)) > weakest) candidate_[s] = 1;
    }
    for (Index s = 0; s < n; ++s)
      if (candidate_[s]) candidates_.push_back(s);
    set_stress_limits();  // for the next steps' state updates
  }
  const Index count = static_cast<Index>(candidates_.size());
  if (count == 0) return;
  for (Index c = 0; c < count; ++c) candidate_[candidates_[c]] = c + 1;
  principal_.resize(count);
  plane_.resize(count);
  seeds_.assign(count, 0);
  // The exact principal stress of every candidate (the others' is below their threshold,
  // so they cannot win the comparison below), then each candidate's verdict; both passes
  // write per candidate only, and every seed is decided before any disk exists, so a crack
  // seeded this step does not take its particle out of its neighbours' comparison. One team
  // for both, and only for many candidates (the tear has about a hundred a step, which cost
  // less than waking a team).
#pragma omp parallel if (count > kParallelCandidates)
  {
#pragma omp for schedule(dynamic, 16)
    for (Index c = 0; c < count; ++c) {
      const Index s = candidates_[c], i = e.particle(s);
      CrackPlane& plane = plane_[c];
      if (fibres_of(i)) {
        Vec3 direction;
        principal_[c] = largest_principal_stress(e.stress(s), &direction);
        // The fibre in the corotated frame, where the stress lives.
        const Vec3 fibre = e.rotation(s).transpose() * phi_[i];
        plane = crack_plane(e.stress(s), principal_[c], direction, fibre, tau_along_[i], tau_across_[i]);
      } else {
        principal_[c] = largest_principal_stress(e.stress(s));
        plane.traction = principal_[c];
        plane.threshold = threshold_[i];
        plane.ratio = principal_[c] / threshold_[i];
      }
    }
#pragma omp for schedule(dynamic, 16)
    for (Index c = 0; c < count; ++c) {
      const Index s = candidates_[c], i = e.particle(s);
      const Real ratio = plane_[c].ratio;
      bool seeds = ratio > 1;
      for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s] && seeds; ++k) {
        const Index t = pairs.other_slot[k], j = e.particle(t);
        if (!candidate_[t]) continue;
        const Real other = plane_[candidate_[t] - 1].ratio;
        if (other > ratio || (other == ratio && p.id[j] < p.id[i])) seeds = false;
      }
      seeds_[c] = seeds;
    }
  }
  std::vector<Index> seeds;  // (slots, ascending)
  for (Index c = 0; c < count; ++c)
    if (seeds_[c]) seeds.push_back(candidates_[c]);
  // The Left/Right weighting reads every partner's principal stress.
  auto principal_of = [&](Index t) {
    return candidate_[t] ? principal_[candidate_[t] - 1] : largest_principal_stress(e.stress(t));
  };
  std::vector<StressSample> samples;
  for (Index s : seeds) {
    const Index i = e.particle(s);
    const std::size_t m = static_cast<std::size_t>(p.material[i]);
    const TearingParams tp = m < params_.size() && params_[m] ? *params_[m] : TearingParams{};
    Vec3 axis;
    const CrackPlane& plane = plane_[candidate_[s] - 1];
    Real v = plane.traction, tau = plane.threshold;
    if (const FibreParams* f = fibres_of(i)) {
      // The chosen plane's normal in the current frame, steered by the fibre (paper eq. 6'),
      // less so the faster the material is pulled.
      const Real beta = effective_penalty(penalty_[i], mean_rate_[i], f->reference_rate, f->rate_exponent);
      const Vec3 normal = tp.normal_from_neighbourhood && plane.principal
                              ? neighbourhood_principal_direction(s)
                              : Vec3((e.rotation(s) * plane.normal).normalized());
      axis = steer_crack_normal(normal, phi_[i], beta);
    } else {
      // The crack plane's normal: the principal direction, rotated into the current frame.
      Vec3 direction;
      v = largest_principal_stress(e.stress(s), &direction);
      axis = tp.normal_from_neighbourhood ? neighbourhood_principal_direction(s)
                                          : Vec3((e.rotation(s) * direction).normalized());
    }
    const Vec3 xi = e.current_position(s);
    samples.clear();
    for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k) {
      const Index t = pairs.other_slot[k];
      samples.push_back({e.current_position(t), e.mass(t), principal_of(t)});
    }
    const Real h = e.support(s);
    // The centre leaves the particle toward the more stressed side, by at most location_bias
    // of the nearest reference spacing: a plane through the particle itself would cut its
    // pairs on whichever side the eigenvector's arbitrary sign picks, and two particles
    // facing each other across a crack tip would then start two parallel cracks.
    Real spacing = std::numeric_limits<Real>::infinity();
    for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k)
      spacing = std::min(spacing, (e.reference_position(pairs.other_slot[k]) - e.reference_position(s)).norm());
    if (!std::isfinite(spacing)) continue;  // no pairs left: nothing to cut
    const Real bias = stress_side_bias(xi, axis, h, samples);
    FractureDisk disk;
    disk.axis = axis;
    disk.centre = xi + (bias * tp.location_bias * spacing) * axis;
    disk.radius = crack_radius(tp, v, tau, h);
    disk.rigidity = rigidity_[i];
    insert(disk, tp.growth_steps, std::to_string(p.id[i]));
    pending_.back().source_particle = i;
    pending_.back().offset = disk.centre - xi;
    opening_until_[i] = step + tp.growth_steps;
  }
}

Vec3 Tearing::neighbourhood_principal_direction(Index s) const {
  // Each stress lives in its particle's corotated frame: R sigma R^T takes it to the world.
  const ElasticSolid& e = *elastic_;
  const ReferencePairs& pairs = e.pairs();
  const CubicSplineKernel kernel(e.support(s));
  const Vec3 xs = e.current_position(s);
  auto world = [&](Index t) { return Mat3(e.rotation(t) * e.stress(t) * e.rotation(t).transpose()); };
  Mat3 mean = e.mass(s) * kernel.value(0) * world(s);
  for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k) {
    const Index t = pairs.other_slot[k];
    mean += e.mass(t) * kernel.value((e.current_position(t) - xs).norm()) * world(t);
  }
  Vec3 direction;
  largest_principal_stress(mean, &direction);  // the weights' sum scales it, not its axes
  return direction.normalized();
}

void Tearing::grow(const System& system, GrowingDisk& d, GrowResult& out, GrowScratch& scratch) const {
  std::vector<std::pair<Index, Real>>& increments = out.increments;
  increments.clear();
  out.opening.clear();
  const ElasticSolid& e = *elastic_;
  const ParticleSet& p = system.particles();
  const Real scale = system.sim_scale();
  // The radius grows from 0.25 k to k over G steps (the paper found that steadier).
  FractureDisk disk = d.disk;
  if (d.growth_steps > 1) disk.radius *= 0.25 + 0.75 * d.grown / (d.growth_steps - 1);
  if (d.source_particle >= 0 && e.slot_of(d.source_particle) >= 0) {
    disk.centre = e.current_position(e.slot_of(d.source_particle)) + d.offset;
    d.disk.centre = disk.centre;
  }
  // A crossing pair has an end within half its length of the crossing point, so within the
  // disk's extent plus half the longest pair (2.5 h) of the disk: along world axis c the disk
  // reaches k sqrt(1 - a_c^2) from its centre. The hash holds positions from its last
  // build, which lag by at most hash_lag().
  // The query widens the box by the lag. Of the particles it finds, only those now within
  // half a pair's length of the disk (of its plane, and of its rim in the plane) can end a
  // crossing pair, and only their pairs are looked at.
  const Real lag = system.hash_lag();
  const Real margin = 0.5 * kBreakLength * max_support_ / scale;
  Vec3 reach;
  for (int c = 0; c < 3; ++c)
    reach[c] = disk.radius / scale * std::sqrt(std::max<Real>(0, 1 - disk.axis[c] * disk.axis[c])) + margin;
  const Vec3 c = disk.centre / scale;
  std::vector<Index>& query = scratch.query;
  query.clear();
  system.hash().query_aabb(c - reach - Vec3::Constant(lag), c + reach + Vec3::Constant(lag), query);
  const Real end_reach = margin * (1 + 1e-9), rim_reach = (disk.radius / scale + margin) * (1 + 1e-9);
  const Real rim_reach2 = rim_reach * rim_reach;
  // The particles that can end a crossing pair (accepted), marked by this growth's stamp.
  std::vector<Index>& accepted = scratch.accepted;
  accepted.clear();
  std::vector<std::uint8_t>& mark = scratch.slot_stamp;
  if (mark.size() != e.slots()) mark.assign(e.slots(), 0), scratch.stamp = 0;
  if (++scratch.stamp == 0) std::fill(mark.begin(), mark.end(), 0), scratch.stamp = 1;
  for (Index i : query) {
    if (i >= static_cast<Index>(p.size())) continue;
    const Index s = e.slot_of(i);
    if (s < 0) continue;
    const Vec3 r = e.current_position(s) / scale - c;
    const Real along = disk.axis.dot(r);
    if (std::abs(along) > end_reach || r.squaredNorm() - along * along > rim_reach2) continue;
    accepted.push_back(s);
    mark[s] = scratch.stamp;
  }
  // Their pairs, each once (a pair with both ends accepted from its smaller slot), straight
  // from the slots' lists: a pair's ends are looked up (pairs.pairs, in pair order) only where
  // its segment crosses the disk's plane, which few do. Within a disk the order does not
  // matter (each pair gets one increment from it); across disks the increments add in disk
  // order.
  const ReferencePairs& pairs = e.pairs();
  // Pairs new to the disk are appended past the sorted part of `given` and merged in once at
  // the end (inserting each in place moved the whole tail: quadratic in a disk's pairs).
  // Each pair is met once, so a key found new is not met again this step.
  const auto sorted_end = static_cast<std::ptrdiff_t>(d.given.size());
  for (Index s : accepted) {
    const Real side_s = plane_side(disk, e.current_position(s));
    for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k) {
      const Index t = pairs.other_slot[k];
      if (t < s && mark[t] == scratch.stamp) continue;  // (taken from t)
      if (!crosses_plane(side_s, plane_side(disk, e.current_position(t)))) continue;  // (disk_opacity: 0)
      const Index pk = pairs.pair_ids[k];
      const Index a = pairs.pairs[pk].a, b = pairs.pairs[pk].b;  // (the crossing from a to b)
      const Real alpha = disk_opacity(disk, e.current_position(a), e.current_position(b));
      if (!(alpha > 0)) continue;
      const auto key = pair_key(p.id[e.particle(a)], p.id[e.particle(b)]);
      const auto end = d.given.begin() + sorted_end;
      auto it = std::lower_bound(d.given.begin(), end, key,
                                 [](const auto& entry, const auto& k2) { return entry.first < k2; });
      Real* given = nullptr;
      if (it == end || it->first != key) {
        d.given.push_back({key, 0});
        given = &d.given.back().second;
        ++d.pairs_touched;
      } else {
        given = &it->second;
      }
      // The particles a growing disk reaches belong to its crack: none seeds another while it
      // is still opening.
      out.opening.push_back(e.particle(a));
      out.opening.push_back(e.particle(b));
      // Each growth step adds only the increase over what this disk already gave the pair.
      const Real increase = alpha - *given;
      if (!(increase > 0)) continue;
      *given = alpha;
      increments.emplace_back(pk, increase);
    }
  }
  std::sort(d.given.begin() + sorted_end, d.given.end());
  std::inplace_merge(d.given.begin(), d.given.begin() + sorted_end, d.given.end());
}

void Tearing::add_memory_usage(MemoryUsage& out) const {
  out.add("tearing.control_maps", rigidity_);
  out.add("tearing.control_maps", threshold_);
  out.add("tearing.fibres", fibre_material_);
  out.add("tearing.fibres", theta_);
  out.add("tearing.fibres", phi_);
  out.add("tearing.fibres", penalty_);
  out.add("tearing.fibres", tau_along_);
  out.add("tearing.fibres", tau_across_);
  out.add("tearing.fibres", mean_rate_);
  out.add("tearing.crack_criterion", opening_until_);
  out.add("tearing.crack_criterion", candidate_);
  out.add("tearing.crack_criterion", candidates_);
  out.add("tearing.crack_criterion", seeds_);
  out.add("tearing.crack_criterion", principal_);
  out.add("tearing.crack_criterion", plane_);
  std::size_t disks = MemoryUsage::held(pending_) + MemoryUsage::held(growing_);
  for (const auto* list : {&pending_, &growing_})
    for (const GrowingDisk& d : *list) disks += MemoryUsage::held(d.given);
  out.add("tearing.disks", disks);
  out.add("tearing.records", finished_);
  out.add("tearing.records", breaks_);
  std::size_t scratch = MemoryUsage::held(grow_results_) + MemoryUsage::held(grow_scratch_) + MemoryUsage::held(by_cut_) +
                        MemoryUsage::held(step_increments_) + MemoryUsage::held(step_first_) +
                        MemoryUsage::held(step_dropped_) + MemoryUsage::held(step_still_);
  for (const GrowResult& r : grow_results_) scratch += MemoryUsage::held(r.increments) + MemoryUsage::held(r.opening);
  for (const GrowScratch& g : grow_scratch_)
    scratch += MemoryUsage::held(g.query) + MemoryUsage::held(g.accepted) + MemoryUsage::held(g.slot_stamp);
  out.add("tearing.scratch", scratch);
}

void Tearing::update_topology(System& system) {
  const Real t0 = system.time(), t1 = system.time() + system.dt();
  if (!fibre_material_.empty()) update_fibres(system.dt());
  for (const auto& sd : schedule_.due(t0, t1)) insert(sd.disk, sd.growth_steps, sd.source);
  if (any_threshold_) seed_cracks(system);
  for (auto& d : pending_) growing_.push_back(std::move(d));
  pending_.clear();

  // Each disk finds its increments on its own (in parallel from two disks on: a disk's search
  // costs more than waking the team, and a tear grows a handful at a time); then they add up
  // in disk order before A changes, and the particles each disk reached are marked as opening.
  const Index disks = static_cast<Index>(growing_.size());
  const long step = system.step_count();
  // (Member scratch, cleared: a step allocates nothing unless its disks find more pairs
  // than an earlier step's did.)
  std::vector<std::pair<Index, Real>>& increments = step_increments_;
  std::vector<std::size_t>& first = step_first_;
  increments.clear();
  first.assign(disks + 1, 0);
  if (grow_results_.size() < static_cast<std::size_t>(disks)) grow_results_.resize(disks);
  if (grow_scratch_.size() < static_cast<std::size_t>(omp_get_max_threads())) grow_scratch_.resize(omp_get_max_threads());
#pragma omp parallel for schedule(dynamic, 1) if (disks > 1)
  for (Index k = 0; k < disks; ++k) grow(system, growing_[k], grow_results_[k], grow_scratch_[omp_get_thread_num()]);
  for (Index k = 0; k < disks; ++k) {
    first[k] = increments.size();
    const GrowResult& g = grow_results_[k];
    increments.insert(increments.end(), g.increments.begin(), g.increments.end());
    const long opening = step + (growing_[k].growth_steps - growing_[k].grown);
    for (Index i : g.opening) opening_until_[i] = std::max(opening_until_[i], opening);
  }
  first[disks] = increments.size();
  const auto dropped_pairs = elastic_->change_visibility(increments, elastic_->overstretched_pairs());
  std::vector<Index>& dropped = step_dropped_;
  dropped.clear();
  // The pairs a cut (no seeding particle) reached this step, sorted, to tell its breaks apart.
  by_cut_.clear();
  for (Index k = 0; k < disks; ++k)
    if (growing_[k].source_particle < 0)
      for (std::size_t m = first[k]; m < first[k + 1]; ++m) by_cut_.push_back(increments[m].first);
  std::sort(by_cut_.begin(), by_cut_.end());
  const ParticleSet& p = system.particles();
  for (const auto& d : dropped_pairs) {
    dropped.push_back(d.id);
    const Vec3 mid = 0.5 * (elastic_->current_position(d.a) + elastic_->current_position(d.b));
    breaks_.push_back({system.step_count() + 1, mid, p.id[elastic_->particle(d.a)], p.id[elastic_->particle(d.b)],
                       std::binary_search(by_cut_.begin(), by_cut_.end(), d.id)});
  }

  std::vector<GrowingDisk>& still = step_still_;
  still.clear();
  for (std::size_t k = 0; k < growing_.size(); ++k) {
    GrowingDisk& d = growing_[k];
    for (std::size_t m = first[k]; m < first[k + 1]; ++m)
      if (std::binary_search(dropped.begin(), dropped.end(), increments[m].first)) ++d.pairs_broken;
    if (++d.grown < d.growth_steps) {
      still.push_back(std::move(d));
      continue;
    }
    finished_.push_back({system.step_count() + 1, t1, d.disk, d.source, d.pairs_touched, d.pairs_broken});
  }
  growing_.swap(still);
}

void Tearing::on_particles_changed(const std::vector<Index>& old_to_new, std::size_t new_size) {
  std::vector<Real> rigidity(new_size, 1), threshold(new_size, kNever);
  std::vector<long> opening(new_size, 0);
  for (std::size_t i = 0; i < old_to_new.size() && i < rigidity_.size(); ++i) {
    const Index j = old_to_new[i];
    if (j < 0) continue;
    rigidity[j] = rigidity_[i];
    threshold[j] = threshold_[i];
    opening[j] = opening_until_[i];
  }
  rigidity_.swap(rigidity);
  threshold_.swap(threshold);
  opening_until_.swap(opening);
  if (!fibre_material_.empty()) {
    auto remap_vector = [&](auto& v, auto fill) {
      std::remove_reference_t<decltype(v)> out(new_size, fill);
      for (std::size_t i = 0; i < old_to_new.size() && i < v.size(); ++i)
        if (old_to_new[i] >= 0) out[old_to_new[i]] = v[i];
      v.swap(out);
    };
    remap_vector(fibre_material_, std::int32_t{-1});
    remap_vector(theta_, Vec3::Zero().eval());
    remap_vector(phi_, Vec3::Zero().eval());
    remap_vector(penalty_, Real{1});
    remap_vector(mean_rate_, Real{0});
    remap_vector(tau_along_, kNever);
    remap_vector(tau_across_, kNever);
  }
  auto remap = [&](GrowingDisk& d) {
    if (d.source_particle >= 0)
      d.source_particle = d.source_particle < static_cast<Index>(old_to_new.size()) ? old_to_new[d.source_particle] : -1;
  };
  for (auto& d : pending_) remap(d);
  for (auto& d : growing_) remap(d);
  candidates_.clear(), candidate_.clear();  // (per slot: marked afresh at the next seeding)
}

Real Tearing::crack_roughness(const System& system, long* count) const {
  return crack_roughness(system, elastic_->piece_labels(), count);
}

Real Tearing::crack_roughness(const System& system, const std::vector<Index>& label, long* count) const {
  const ElasticSolid& e = *elastic_;
  const ParticleSet& p = system.particles();
  std::unordered_map<ParticleId, Index> piece_of;
  piece_of.reserve(e.slots());
  for (std::size_t s = 0; s < e.slots(); ++s) piece_of[p.id[e.particle(static_cast<Index>(s))]] = label[s];
  std::vector<Vec3> points;
  for (const Break& b : breaks_) {
    const auto ia = piece_of.find(b.a), ib = piece_of.find(b.b);
    if (ia == piece_of.end() || ib == piece_of.end()) continue;
    const Index pa = ia->second, pb = ib->second;
    if ((pa == 0 && pb == 1) || (pa == 1 && pb == 0)) points.push_back(b.midpoint);
  }
  if (count) *count = static_cast<long>(points.size());
  if (points.size() < 3) return 0;
  Vec3 mean = Vec3::Zero();
  for (const Vec3& x : points) mean += x;
  mean /= static_cast<Real>(points.size());
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& x : points) scatter += (x - mean) * (x - mean).transpose();
  // The best-fit plane's normal is the direction of least scatter; the mean squared distance
  // from it is that eigenvalue over the count.
  const Real least = Eigen::SelfAdjointEigenSolver<Mat3>(scatter).eigenvalues()[0];
  return std::sqrt(std::max<Real>(least, 0) / static_cast<Real>(points.size())) / max_support_;
}

Tearing::CrackDirection Tearing::crack_direction() const {
  CrackDirection out;
  Vec3 mean = Vec3::Zero();
  for (const Break& b : breaks_)
    if (!b.by_cut) mean += b.midpoint, ++out.pairs;
  if (out.pairs < 2) return out;
  mean /= static_cast<Real>(out.pairs);
  Mat3 scatter = Mat3::Zero();
  for (const Break& b : breaks_)
    if (!b.by_cut) scatter += (b.midpoint - mean) * (b.midpoint - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);  // eigenvalues ascend
  out.direction = eig.eigenvectors().col(2).normalized();
  Index largest = 0;
  out.direction.cwiseAbs().maxCoeff(&largest);
  if (out.direction[largest] < 0) out.direction = -out.direction;
  const Real top = eig.eigenvalues()[2];
  out.linearity = top > 0 ? 1 - std::max<Real>(eig.eigenvalues()[1], 0) / top : 0;
  return out;
}

void Tearing::add_statistics(const System& system, StatisticsMap& out) const {
  out["disks"] = static_cast<double>(disks_inserted_);
  long count = 0;
  const std::vector<Index> label = elastic_->piece_labels();  // one union-find for all three
  out["crack_roughness"] = crack_roughness(system, label, &count);
  out["crack_pairs"] = static_cast<double>(count);
  out["largest_piece"] = static_cast<double>(std::count(label.begin(), label.end(), 0));
  out["second_piece"] = static_cast<double>(std::count(label.begin(), label.end(), 1));
}

void Tearing::add_frame_arrays(const System& system, std::vector<ExtensionArray>& out) const {
  const std::size_t n = system.particles().size();
  ExtensionArray damage_array{"damage", 1, std::vector<double>(n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) damage_array.values[i] = damage(static_cast<Index>(i));
  out.push_back(std::move(damage_array));
  // Which piece each particle belongs to (0 the largest; -1 alone or not elastic).
  ExtensionArray piece{"piece", 1, std::vector<double>(n, -1.0)};
  const std::vector<Index> label = elastic_->piece_labels();
  for (std::size_t s = 0; s < label.size(); ++s) piece.values[elastic_->particle(static_cast<Index>(s))] = label[s];
  out.push_back(std::move(piece));
  if (fibre_material_.empty()) return;
  ExtensionArray fibre{"fibre", 3, std::vector<double>(3 * n, 0.0)};  // current, unit; 0 without fibres
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) fibre.values[3 * i + c] = phi_[i][c];
  out.push_back(std::move(fibre));
}

}  // namespace sph
