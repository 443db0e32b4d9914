// The speed/accuracy study's small configuration (`sph study --small`): every point runs
// stable, and its errors fall as the resolution rises: the cantilever's static deflection
// against Euler-Bernoulli, the dam-break front against the finest run (self-convergence; its
// error against Martin & Moyce need not fall, and here it does not).
#include <gtest/gtest.h>

#include "study/trade_study.h"

namespace sph::study {
namespace {

TEST(Study, SmallConfigurationErrorsFallAsResolutionRises) {
  std::vector<StudyPoint> points = study_plan(true);
  run_study(points, SPH_SOURCE_DIR, false);
  std::vector<const StudyPoint*> beam, dam;
  for (const StudyPoint& p : points) {
    ASSERT_TRUE(p.outcome.stable) << p.experiment << " " << p.label;
    std::printf("%s %s: %ld particles, %ld steps, error %.3g %s, vs finest %.3g, %s\n", p.experiment.c_str(),
                p.label.c_str(), p.outcome.particles, p.outcome.steps, p.outcome.error, p.outcome.error_unit.c_str(),
                p.error_vs_finest, p.outcome.detail.c_str());
    (p.experiment == "cantilever" ? beam : dam).push_back(&p);
  }
  ASSERT_EQ(beam.size(), 2u);
  ASSERT_EQ(dam.size(), 3u);
  // Finer lattices: more particles and (the adaptive step) more, shorter steps.
  EXPECT_GT(beam[1]->outcome.particles, beam[0]->outcome.particles);
  EXPECT_GT(beam[1]->outcome.steps, beam[0]->outcome.steps);
  EXPECT_GT(beam[0]->outcome.error, beam[1]->outcome.error);  // 3 across, then 4
  EXPECT_LT(beam[1]->outcome.error, 25.0);                       // within a quarter of beam theory
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(dam[k]->outcome.sim_time, dam[0]->outcome.sim_time, 1e-12);  // each ends at T = 2.547
    EXPECT_LT(dam[k]->outcome.error, 15.0);  // within 15% of the experiment at every resolution
  }
  EXPECT_GT(dam[0]->error_vs_finest, dam[1]->error_vs_finest);  // 12 across, then 16
  EXPECT_GT(dam[1]->error_vs_finest, 0.0);
  EXPECT_EQ(dam[2]->error_vs_finest, 0.0);  // the finest is the reference
}

// The whole study sweeps the fluid's precision on the dam break: the float force sum at the
// scene's spacing and at the next finer one, every other point in double.
TEST(Study, TheWholePlanSweepsTheFluidPrecision) {
  int single = 0;
  for (const StudyPoint& p : study_plan(false)) {
    EXPECT_EQ(p.setting.single_precision, p.knob == "precision") << p.experiment << " " << p.label;
    if (!p.setting.single_precision) continue;
    ++single;
    EXPECT_EQ(p.experiment, "dam_break");
  }
  EXPECT_EQ(single, 2);
}

}  // namespace
}  // namespace sph::study
