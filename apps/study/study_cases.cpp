#include "study/study_cases.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "common/quality.h"
#include "common/scene_parse.h"
#include "fracture/tearing.h"
#include "runner/build.h"
#include "study/beam_theory.h"

namespace sph::study {

namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return json::parse(in);
}

// Every point steps adaptively, at its Courant number or its quality preset's, the scene's
// dt no cap.
void apply_step_policy(json& j, const Setting& s) {
  if (s.quality.empty()) {
    j["solver"]["dt_policy"] = "adaptive";
    j["solver"]["courant"] = s.courant;
  } else {
    j["quality"] = s.quality;
  }
  j["solver"]["dt"] = 0.01;
  j["solver"]["dt_min"] = 1e-9;
}

void apply_elastic_knobs(json& material, const Setting& s) {
  if (!s.quality.empty()) return;  // the preset's cap
  if (s.neighbour_cap == 0) material["neighbours"] = "all";
  else if (s.neighbour_cap > 0) material["neighbours"] = s.neighbour_cap;
  if (s.kernel_support > 0) material["kernel_support"] = s.kernel_support;
}

std::unique_ptr<System> build(const json& j, const std::string& file) {
  return build_system(parse_scene(j, file, default_material_registry()));
}

// Finite and slower than `speed_limit` (m/s): what a bounded run of these scenes keeps.
bool bounded(const System& system, Real speed_limit) {
  for (std::size_t i = 0; i < system.particles().size(); ++i) {
    const Vec3& x = system.particles().position[i];
    const Vec3& v = system.particles().velocity[i];
    if (!x.allFinite() || !(v.norm() < speed_limit)) return false;
  }
  return true;
}

// Steps `system` to `t_end` (the adaptive step lands on it), timing the steps; `each_step`
// runs after every step.
template <class EachStep>
void advance_to(System& system, Real t_end, Outcome& o, EachStep each_step) {
  system.set_time_limit(t_end);
  const auto t0 = Clock::now();
  while (system.time() < t_end * (1 - 1e-12)) {
    system.step();
    ++o.steps;
    each_step();
  }
  o.wall_s += std::chrono::duration<double>(Clock::now() - t0).count();
  o.sim_time = system.time();
}

Index nearest_particle(const System& system, const Vec3& point) {
  Index best = 0;
  Real best_d = INFINITY;
  for (std::size_t i = 0; i < system.particles().size(); ++i) {
    const Real d = (system.particles().position[i] - point).squaredNorm();
    if (d < best_d) best_d = d, best = static_cast<Index>(i);
  }
  return best;
}

}  // namespace

Outcome run_cantilever(const std::string& source_dir, const Setting& s) {
  const std::string file = source_dir + "/scenes/elastic/cantilever.json";
  json j = read_json(file);
  const Real t = 0.05, L = 0.5, spacing = t / 6 * s.spacing_factor;
  j["bodies"][0]["spacing"] = spacing;
  j["bodies"][0]["shape"]["min"] = {-3 * spacing, 0, 0};  // three layers in the clamp
  j["solver"]["smoothing_radius"] = std::max(0.02, 2.5 * spacing);
  apply_step_policy(j, s);
  apply_elastic_knobs(j["materials"]["beam"], s);
  auto system = build(j, file);
  const json& beam = system->scene().materials[0].params;
  const Real E = beam["youngs_modulus"].get<Real>(), rho = beam["density"].get<Real>();
  const Real g = -system->scene().solver.gravity.z();

  Outcome o;
  o.particles = static_cast<long>(system->particles().size());
  o.error_unit = std::string("%");  // (not from the literal: GCC 12 warns falsely, -Wrestrict)
  // The particle nearest the tip of the centre line, followed by id through renumbering.
  const Index tip_index = nearest_particle(*system, Vec3(L, t / 2, t / 2));
  const ParticleId tip = system->particles().id[tip_index];
  const Real tip_x = system->particles().position[tip_index].x();
  auto tip_z = [&] {
    const auto& p = system->particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] == tip) return p.position[i].z();
    return Real(NAN);
  };
  const Real z0 = tip_z();
  std::vector<Real> time, w;
  advance_to(*system, 0.3, o, [&] {
    if (o.steps % 10 == 0) time.push_back(system->time()), w.push_back(tip_z() - z0);
  });
  o.stable = bounded(*system, 20) && time.size() > 20;
  if (!o.stable) return o;
  const Real expected = euler_bernoulli_deflection(E, rho, g, t, L, tip_x);
  const Real f_expected = euler_bernoulli_first_frequency(E, rho, t, L);
  const ModeFit fit = fit_first_mode(time, w, 0.5 * f_expected, 1.5 * f_expected);
  const Real deflection = -fit.offset;
  o.error = 100 * std::abs(deflection / expected - 1);
  o.samples = {deflection, fit.frequency};
  char text[160];
  std::snprintf(text, sizeof text, "deflection %.2f mm (theory %.2f), frequency %.3f Hz (theory %.3f)", deflection * 1e3,
                expected * 1e3, fit.frequency, f_expected);
  o.detail = text;
  return o;
}

namespace {
// Martin & Moyce 1952, a = 2.25 in, n^2 = 2: the front Z = z / a at T = t sqrt(2 g / a).
constexpr Real kFrontT[] = {1.219, 1.997, 2.547};
constexpr Real kFrontZ[] = {1.474, 2.292, 2.995};
}  // namespace

Outcome run_dam_break(const std::string& source_dir, const Setting& s) {
  const std::string file = source_dir + "/scenes/validation/dam_break_martin_moyce.json";
  json j = read_json(file);
  const Real f = s.spacing_factor;
  // Every length of the column's lattice scales; the thin channel keeps its 4 layers, also
  // under a quality preset's spacing scale (4 spacings wide is part of the experiment).
  const QualityLevel* level = s.quality.empty() ? nullptr : find_quality_level(s.quality);
  const Real channel = f * (level ? level->spacing_scale : 1);
  j["bodies"][0]["spacing"] = j["bodies"][0]["spacing"].get<Real>() * f;
  j["bodies"][0]["shape"]["max"][1] = j["bodies"][0]["shape"]["max"][1].get<Real>() * channel;
  j["domain"]["max"][1] = j["domain"]["max"][1].get<Real>() * channel;
  j["solver"]["smoothing_radius"] = j["solver"]["smoothing_radius"].get<Real>() * f;
  j["solver"]["particle_radius"] = j["solver"]["particle_radius"].get<Real>() * f;
  if (s.single_precision) j["solver"]["fluid_precision"] = "single";
  apply_step_policy(j, s);
  auto system = build(j, file);
  const Shape& column = *system->scene().bodies[0].shape;
  const Real a = column.max.x() - column.min.x();
  const Real g = -system->scene().solver.gravity.z(), time_unit = std::sqrt(a / (2 * g));

  Outcome o;
  o.particles = static_cast<long>(system->particles().size());
  o.error_unit = std::string("%");  // (not from the literal: GCC 12 warns falsely, -Wrestrict)
  Real error = 0;
  std::string detail = "Z";
  for (int k = 0; k < 3; ++k) {
    advance_to(*system, kFrontT[k] * time_unit, o, [] {});
    if (!bounded(*system, 20)) {
      o.stable = false;
      return o;
    }
    Real front = 0;  // the leading particle, from the column's back wall
    for (const Vec3& x : system->particles().position) front = std::max(front, x.x() - column.min.x());
    const Real Z = front / a;
    o.samples.push_back(Z);
    error += std::abs(Z / kFrontZ[k] - 1) / 3;
    char text[64];
    std::snprintf(text, sizeof text, " %.3f (%.3f)", Z, kFrontZ[k]);
    detail += text;
  }
  o.error = 100 * error;
  o.detail = detail + " at T = 1.22, 2.00, 2.55 (experiment)";
  return o;
}

Real front_difference(const Outcome& run, const Outcome& reference) {
  Real d = 0;
  for (std::size_t k = 0; k < run.samples.size() && k < reference.samples.size(); ++k)
    d += std::abs(run.samples[k] / reference.samples[k] - 1) / static_cast<Real>(run.samples.size());
  return 100 * d;
}

Outcome run_fibre_sheet(const std::string& source_dir, const Setting& s) {
  const std::string file = source_dir + "/scenes/tearing/fibre_peel_fine.json";
  json j = read_json(file);
  const Real spacing = 0.025 * s.spacing_factor;
  // A single layer at the new spacing; grips, seams and the notch are in scene lengths.
  j["bodies"][0]["spacing"] = spacing;
  j["bodies"][0]["shape"]["max"][1] = spacing;
  j["solver"]["smoothing_radius"] = 2 * spacing;
  j["solver"]["particle_radius"] = spacing / 2;
  j["cuts"][0]["center"][1] = spacing / 2;
  json& sheet = j["materials"]["sheet"];
  const Real fibre_degrees = 45;
  const Real angle = fibre_degrees * std::numbers::pi / 180;
  sheet["fibres"]["direction"] = {std::cos(angle), 0, std::sin(angle)};
  sheet["fibres"]["penalty"] = 0;         // beta = 0 ...
  sheet["fibres"]["reference_rate"] = 0;  // ... whatever the rate: the fibres steer fully
  apply_step_policy(j, s);
  apply_elastic_knobs(sheet, s);
  auto system = build(j, file);

  Outcome o;
  o.particles = static_cast<long>(system->particles().size());
  o.error_unit = "degrees";
  advance_to(*system, *system->scene().solver.duration, o, [] {});
  const Tearing* tearing = nullptr;
  for (const auto& e : system->extensions())
    if (auto* t = dynamic_cast<const Tearing*>(e.get())) tearing = t;
  const Tearing::CrackDirection crack = tearing->crack_direction();
  o.stable = bounded(*system, 20) && crack.pairs >= 10;  // it tore past the notch
  if (!o.stable) return o;
  const Real crack_degrees = std::atan2(crack.direction.z(), crack.direction.x()) * 180 / std::numbers::pi;
  const Real d = std::fmod(std::abs(crack_degrees - fibre_degrees) + 360, 180);
  o.error = std::min(d, 180 - d);  // between undirected lines
  o.samples = {crack_degrees, static_cast<Real>(crack.pairs)};
  char text[128];
  std::snprintf(text, sizeof text, "crack at %.1f degrees from x over %ld broken pairs (fibres at 45)",
                std::fmod(crack_degrees + 360, 180), crack.pairs);
  o.detail = text;
  return o;
}

}  // namespace sph::study
