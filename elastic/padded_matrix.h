// 3-vectors and 3 x 3 matrices with their columns padded to four lanes, so that the elastic
// pair sweeps run on whole AVX registers.
#pragma once

#include "common/types.h"

namespace sph {

using Vec4 = Eigen::Matrix<Real, 4, 1>;   // a Vec3 padded to one AVX register
using Mat43 = Eigen::Matrix<Real, 4, 3>;  // a Mat3 with padded columns

}  // namespace sph
