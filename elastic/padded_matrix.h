// 3-vectors and 3 x 3 matrices with their columns padded to four lanes, so that the elastic
// sweeps and the small products of the state update run on whole AVX registers.
#pragma once

#include "common/types.h"

namespace sph {

using Vec4 = Eigen::Matrix<Real, 4, 1>;   // a Vec3 padded to one AVX register
using Mat43 = Eigen::Matrix<Real, 4, 3>;  // a Mat3 with padded columns

// m with its columns padded (the fourth row zero).
[[gnu::always_inline]] inline Mat43 padded(const Mat3& m) {
  Mat43 out;
  out << m, Eigen::RowVector3d::Zero();
  return out;
}

// The 3 x 3 product a b, a padded: each column of it one packed sum
// (a.col(0) b(0, c) + a.col(1) b(1, c)) + a.col(2) b(2, c). Eigen's own 3 x 3 products ran
// as scalar loops, some in a call of their own.
[[gnu::always_inline]] inline Mat43 padded_product(const Mat43& a, const Mat3& b) {
  Mat43 out;
  for (int c = 0; c < 3; ++c) out.col(c) = a.col(0) * b(0, c) + a.col(1) * b(1, c) + a.col(2) * b(2, c);
  return out;
}

}  // namespace sph
