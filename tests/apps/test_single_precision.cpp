// solver.fluid_precision "single": the SPH force sum's pair terms in floats
// (fluids/system_simd_single.cpp) against the same sum in doubles, from one state.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "cli_helpers.h"
#include "common/scene_parse.h"
#include "common/state_io.h"
#include "runner/build.h"

namespace sph::test {
namespace {

// The largest |a_single - a_double| over the particles, relative to the largest SPH
// acceleration (pressure and viscosity: a - g) of the double pass, for one step taken by
// both from the state `scene` reaches after `steps` steps.
struct Agreement {
  Real worst = 0, largest = 0;
};
Agreement compare_one_step(Scene scene, long steps) {
  auto reference = build_system(scene);
  for (long s = 0; s < steps; ++s) reference->step();
  StateWriter state;
  reference->save_state(state);
  scene.solver.single_precision_forces = true;
  auto single = build_system(scene);
  StateReader in(state.data(), "state");
  single->load_state(in);
  reference->step();
  single->step();
  const ParticleSet &a = reference->particles(), &b = single->particles();
  EXPECT_EQ(a.size(), b.size());
  Agreement out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.id[i], b.id[i]);
    out.worst = std::max(out.worst, (a.acceleration[i] - b.acceleration[i]).norm());
    out.largest = std::max(out.largest, (a.acceleration[i] - scene.solver.gravity).norm());
  }
  std::printf("%s after %ld steps: accelerations agree within %.3g m/s^2 of at most %.3g m/s^2 (%.2g relative)\n",
              scene.name.c_str(), steps, out.worst, out.largest, out.worst / out.largest);
  return out;
}

// Floats carry about 7 digits: each pair term is good to a few parts in 10^7 of itself, and
// a particle's ~30 terms, which largely cancel inside the fluid, add up to about 10^-5 of
// the largest (measured: 3.4e-6 on the dam break, 4.1e-6 on the column). The difference must not be zero
// either: that would mean the double pass ran.
TEST(SinglePrecisionForces, GiveTheDoubleAccelerationsToFloatRounding) {
#if !defined(__AVX2__)
  GTEST_SKIP() << "the single-precision force pass is an AVX2 one: this build runs the double pass "
                  "(AreReportedUnusedWhereTheScalarPassRuns checks that sph says so)";
#endif
  const auto& kinds = default_material_registry();
  // The dam break mid-collapse (0.1 s: the surge on the floor, mirror walls, viscosity).
  const Agreement dam = compare_one_step(load_scene(source_path("scenes/fluids/dam_break.json"), kinds), 500);
  EXPECT_GT(dam.worst, 0.0);
  EXPECT_LT(dam.worst, 1e-4 * dam.largest);
  // With the renormalised pressure gradient, which the force pass reads as p_i / m_i.
  const Agreement column =
      compare_one_step(load_scene(source_path("scenes/validation/hydrostatic_column.json"), kinds), 200);
  EXPECT_GT(column.worst, 0.0);
  EXPECT_LT(column.worst, 1e-4 * column.largest);
}

// Where a material stays out of pressure the scalar force pass runs, in double whatever
// fluid_precision says: the option changes nothing there (the same bits).
TEST(SinglePrecisionForces, TheScalarPassStaysDouble) {
  const auto& kinds = default_material_registry();
  nlohmann::json j = nlohmann::json::parse(read_text(source_path("scenes/fluids/dam_break.json")));
  j["materials"]["unused_solid"] = {
      {"kind", "elastic"}, {"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}, {"density", 1000}, {"in_pressure", false}};
  Scene scene = parse_scene(j, source_path("scenes/fluids/dam_break.json"), kinds);
  const Agreement scalar = compare_one_step(scene, 100);
  EXPECT_EQ(scalar.worst, 0.0);
}

// `sph validate` (and `sph run`) warn where the option cannot take effect: a scene whose
// force pass is the scalar one (the hanging sheet: elastic, outside SPH pressure), and not
// where it applies (the dam break) or where it is not asked for.
TEST(SinglePrecisionForces, AreReportedUnusedWhereTheScalarPassRuns) {
  const std::string single = " --set solver.fluid_precision=single";
  const std::string warning = "fluid_precision \"single\" has no effect";
  const CommandResult sheet = run_sph("validate " + source_path("scenes/elastic/hanging_sheet.json") + single);
  EXPECT_EQ(sheet.exit_code, 0) << sheet.out;
  EXPECT_NE(sheet.out.find(warning), std::string::npos) << sheet.out;
  const CommandResult plain = run_sph("validate " + source_path("scenes/elastic/hanging_sheet.json"));
  EXPECT_EQ(plain.out.find(warning), std::string::npos) << plain.out;
  const CommandResult dam = run_sph("validate " + source_path("scenes/fluids/dam_break.json") + single);
  EXPECT_EQ(dam.exit_code, 0) << dam.out;
#if defined(__AVX2__)
  EXPECT_EQ(dam.out.find(warning), std::string::npos) << dam.out;
#else
  EXPECT_NE(dam.out.find(warning), std::string::npos) << dam.out;  // (no AVX2: no single-precision pass)
#endif
}

}  // namespace
}  // namespace sph::test
