// The numerical extremes suite (docs/stability.md, "The numerical extremes suite"): each case
// runs `sph run` on a shipped scene (with --set overrides) or a scene of
// tests/scenes/extremes/, and must end either bounded (exit 0) or stopped by the runtime
// guard (exit 3, a diagnostic naming step, particle and quantity); never another exit code,
// never a non-finite frame. Hangs are caught by the ctest TIMEOUT of tests/CMakeLists.txt:
// every case's step count keeps it to seconds.
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "../apps/cli_helpers.h"
#include "common/frame_io.h"

namespace sph::test {

namespace fs = std::filesystem;

inline constexpr double kG = 9.81;  // m/s^2, the scenes' gravity

// What a run left behind, read before its folder goes.
struct Outcome {
  int exit_code = -1;
  std::string log;
  nlohmann::json summary;
  Csv stats;
  std::vector<io::Frame> frames;

  long steps() const { return summary.value("steps", -1L); }
  double energy_excess() const {
    return summary.contains("energy_excess") && summary["energy_excess"].is_number() ? summary["energy_excess"].get<double>()
                                                                                    : NAN;
  }
  double stat(const std::string& key) const { return summary.value(key, double(NAN)); }  // (a float default would round)
  // The largest speed in any frame (m/s, sim_scale 1 in these scenes) and in stats.csv.
  double largest_speed() const {
    double v = 0;
    for (const double s : stats.column("max_speed")) v = std::max(v, s);
    for (const auto& f : frames)
      for (const auto& a : f.arrays)
        if (a.name == "velocity")
          for (std::size_t i = 0; i + 2 < a.reals.size(); i += 3)
            v = std::max(v, std::sqrt(a.reals[i] * a.reals[i] + a.reals[i + 1] * a.reals[i + 1] +
                                      a.reals[i + 2] * a.reals[i + 2]));
    return v;
  }
  // How far (scene units) any particle of any frame was outside the box [lo, hi]: 0 if none.
  double largest_excursion(const Vec3& lo, const Vec3& hi) const {
    double out = 0;
    for (const auto& f : frames)
      for (std::size_t i = 0; i + 2 < f.points.size(); i += 3)
        for (int k = 0; k < 3; ++k) out = std::max({out, lo[k] - f.points[i + k], f.points[i + k] - hi[k]});
    return out;
  }
  const std::vector<double>* array(const io::Frame& f, const std::string& name) const {
    for (const auto& a : f.arrays)
      if (a.name == name) return &a.reals;
    return nullptr;
  }
};

// Runs `sph run SCENE ARGS` into a fresh folder and reads what it wrote. Checks what holds
// for every case: exit 0 or 3, a summary whose status matches, and every frame whole and
// finite (positions and every real array).
inline Outcome run_case(const std::string& scene, const std::string& args) {
  TempDir out("extremes");
  Outcome o;
  const auto r = run_sph("run " + scene + " " + args + " --quiet --force --out " + out.str());
  o.exit_code = r.exit_code;
  o.log = r.out;
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 3) << "exit " << r.exit_code << ": " << r.out;
  if (!fs::exists(out.path / "summary.json")) {
    ADD_FAILURE() << "no summary.json: " << r.out;
    return o;
  }
  o.summary = nlohmann::json::parse(read_text(out.path / "summary.json"));
  o.stats = read_csv(out.path / "stats.csv");
  EXPECT_EQ(o.summary["status"], r.exit_code == 0 ? "ok" : "unstable") << r.out;
  const auto frames = io::read_pvd((out.path / "frames.pvd").string());
  EXPECT_GE(frames.size(), 1u);
  for (const auto& [time, file] : frames) {
    io::Frame f = io::read_frame((out.path / file).string());
    bool finite = std::all_of(f.points.begin(), f.points.end(), [](double x) { return std::isfinite(x); });
    for (const auto& a : f.arrays)
      finite = finite && std::all_of(a.reals.begin(), a.reals.end(), [](double x) { return std::isfinite(x); });
    EXPECT_TRUE(finite) << file << " holds a non-finite value";
    o.frames.push_back(std::move(f));
  }
  for (const auto& row : o.stats.rows)
    for (const double x : row) EXPECT_TRUE(std::isfinite(x)) << "stats.csv holds a non-finite value";
  return o;
}

// A guard stop: exit 3 before the last step, its diagnostic naming the step, the particle
// (persistent id and material) and the quantity that failed.
inline void expect_guard_stop(const Outcome& o, long steps_asked) {
  EXPECT_EQ(o.exit_code, 3) << o.log;
  if (!o.summary.contains("diagnostic")) {
    ADD_FAILURE() << "no diagnostic: " << o.log;
    return;
  }
  const std::string d = o.summary["diagnostic"];
  EXPECT_EQ(d.rfind("step " + std::to_string(o.steps()) + ":", 0), 0u) << d;
  EXPECT_NE(d.find("particle id "), std::string::npos) << d;
  EXPECT_NE(d.find("(material "), std::string::npos) << d;
  EXPECT_TRUE(d.find("non-finite") != std::string::npos || d.find("above the energy budget") != std::string::npos) << d;
  EXPECT_LT(o.steps(), steps_asked);
  std::printf("  guard stop at step %ld of %ld, energy_excess %.3g: %s\n", o.steps(), steps_asked, o.energy_excess(),
              d.c_str());
}

// A bounded run: exit 0, all steps run, energy within the budget by the margin.
inline void expect_bounded(const Outcome& o, long steps_asked) {
  EXPECT_EQ(o.exit_code, 0) << o.log;
  EXPECT_EQ(o.steps(), steps_asked);
  EXPECT_LT(o.energy_excess(), 1.0);
  std::printf("  bounded: %ld steps, energy_excess %.3g, largest speed %.4g m/s\n", o.steps(), o.energy_excess(),
              o.largest_speed());
}

// Explicit step limit of a damped elastic material (docs/scene-format.md, "Choosing dt"):
// c_p = sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho)), c = sqrt(c_p^2 + k_p), omega = 2 c / dx,
// zeta = omega t_d / 2, dt_max = (2 / omega)(sqrt(1 + zeta^2) - zeta) (leapfrog on the
// fastest mode, Kelvin-Voigt damping). omega = 2 c / dx is the top of a 1-D chain's spectrum;
// the 3-D body's fastest modes sit higher (diagonal pairs, corrected gradients at the
// surface), so this is an upper bound of the true limit: at or past it a run must blow up.
// (Measured on the jelly drop, the true limit is 0.87 of it at nu = 0 and 0.3, 0.48 at 0.45.)
inline double elastic_dt_limit(double E, double nu, double rho, double dx, double damping_time,
                               double pressure_stiffness) {
  const double c_p2 = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho);
  const double c = std::sqrt(c_p2 + pressure_stiffness);
  const double omega = 2 * c / dx, zeta = omega * damping_time / 2;
  return 2 / omega * (std::sqrt(1 + zeta * zeta) - zeta);
}

// A fluid column at rest from stats row `from` on: its largest speed under 1e-3 sqrt(g H)
// and its kinetic energy under 1e-6 of its potential energy above the floor (z = 0). H is its height
// (top particle plus half a spacing) and the potential energy sum m g z over frame 0.
inline void expect_at_rest(const Outcome& o, std::size_t from) {
  const io::Frame& first = o.frames.at(0);
  const auto& mass = *o.array(first, "mass");
  double top = 0, potential = 0;
  for (std::size_t i = 0; i < mass.size(); ++i) {
    top = std::max(top, first.points[3 * i + 2]);
    potential += mass[i] * kG * first.points[3 * i + 2];  // the floor is z = 0
  }
  const double H = top + 0.005, speed_limit = 1e-3 * std::sqrt(kG * H), energy_limit = 1e-6 * potential;
  const auto step = o.stats.column("step"), speed = o.stats.column("max_speed"), kinetic = o.stats.column("kinetic_energy");
  double worst_speed = 0, worst_energy = 0;
  for (std::size_t r = from; r < speed.size(); ++r) {
    EXPECT_LT(speed[r], speed_limit) << "step " << step[r];
    EXPECT_LT(kinetic[r], energy_limit) << "step " << step[r];
    worst_speed = std::max(worst_speed, speed[r]);
    worst_energy = std::max(worst_energy, kinetic[r]);
  }
  std::printf("  from step %g: largest speed %.3g m/s (limit %.3g), kinetic energy %.3g J (limit %.3g J of %.3g J)\n",
              step.at(from), worst_speed, speed_limit, worst_energy, energy_limit, potential);
}

}  // namespace sph::test
