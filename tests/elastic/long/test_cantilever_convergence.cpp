// The cantilever's static deflection error shrinks as the resolution grows.
#include "../beam_fit.h"

namespace sph::test {
namespace {

TEST(CantileverConvergence, DeflectionErrorShrinksOverThreeResolutions) {
  std::vector<Real> errors;
  for (int n : {5, 6, 7}) {
    const BeamResult r = run_cantilever(n);
    errors.push_back(std::abs(r.static_deflection / r.expected_deflection - 1));
    std::printf("n = %d: static deflection error %+.2f%%, first-mode frequency error %+.2f%%\n", n,
                100 * (r.static_deflection / r.expected_deflection - 1), 100 * (r.frequency / r.expected_frequency - 1));
  }
  EXPECT_LT(errors[1], errors[0]);
  EXPECT_LT(errors[2], errors[1]);
  EXPECT_LT(errors[2], 0.10);
}

}  // namespace
}  // namespace sph::test
