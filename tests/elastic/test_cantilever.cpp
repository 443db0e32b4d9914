// The cantilever against beam theory: static deflection under its own weight and the first
// bending frequency (scenes/elastic/cantilever.json; three resolutions in long/).
#include "beam_fit.h"

namespace sph::test {
namespace {

TEST(Cantilever, StaticDeflectionAndFirstModeMatchBeamTheory) {
  const BeamResult r = run_cantilever(6);
  const Real deflection_error = r.static_deflection / r.expected_deflection - 1;
  const Real frequency_error = r.frequency / r.expected_frequency - 1;
  std::printf("n = 6: static tip deflection %.3f mm (Euler-Bernoulli %.3f mm, %+.1f%%), first mode %.3f Hz "
              "(%.3f Hz, %+.1f%%)\n",
              1e3 * r.static_deflection, 1e3 * r.expected_deflection, 100 * deflection_error, r.frequency,
              r.expected_frequency, 100 * frequency_error);
  EXPECT_LT(r.largest_deflection, 0.1 * r.length);  // small deflection: beam theory applies
  EXPECT_LT(std::abs(deflection_error), 0.10);
  EXPECT_LT(std::abs(frequency_error), 0.10);
}

}  // namespace
}  // namespace sph::test
