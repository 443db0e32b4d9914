// What a particle's state is from the sums its pair sweep gathered (Becker 2009 with our
// kernel correction, ElasticSolid::update_state): the rotation of the moment matrix, the
// corotated displacement and velocity gradients, strain, stress, energy terms, and the
// inputs of the force sweep. Written once for T = Real (one particle) and T = lanes::Lanes
// (four at a time): every lane goes through the same operations as the scalar code, so a
// particle's bits do not depend on whether, or beside which others, it was updated in lanes.
#pragma once

#include <cmath>

#include "elastic/lanes.h"

namespace sph::corotated {

using lanes::select;

template <class T>
struct M3 {
  T m[3][3];  // row, column
  T& operator()(int r, int c) { return m[r][c]; }
  const T& operator()(int r, int c) const { return m[r][c]; }
};

template <class T>
using MaskOf = decltype(T() < T());

template <class T>
[[gnu::always_inline]] inline M3<T> product(const M3<T>& a, const M3<T>& b) {  // (a_r0 b_0c + a_r1 b_1c) + a_r2 b_2c
  M3<T> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = a(r, 0) * b(0, c) + a(r, 1) * b(1, c) + a(r, 2) * b(2, c);
  return out;
}
template <class T>
M3<T> transposed(const M3<T>& a) {
  M3<T> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = a(c, r);
  return out;
}
template <class T>
T trace(const M3<T>& a) {
  return (a(0, 0) + a(1, 1)) + a(2, 2);
}
template <class T>
T double_dot(const M3<T>& a, const M3<T>& b) {  // sum of a_rc b_rc, row by row
  T sum = a(0, 0) * b(0, 0);
  for (int k = 1; k < 9; ++k) sum = sum + a(k / 3, k % 3) * b(k / 3, k % 3);
  return sum;
}

// Converged when a Newton step rotates by less than this (radians): the error after a step
// of size d is of order d^2, far below round-off in the strain.
constexpr Real kConvergedStep = 1e-5;

// The rotation matrix of the rotation vector w (angle |w|), from its unit quaternion
// (cos(|w|/2), sin(|w|/2) w/|w|); below 1e-3 rad a Taylor series, exact to round-off there,
// saves the sine and cosine (taken lane by lane where a lane needs them).
template <class T>
M3<T> rotation_of(const T (&w)[3], const T& angle) {
  const T a2 = angle * angle;
  T c = (1 - a2 / 8) + (a2 * a2) / 384, s_over_angle = 0.5 - a2 / 48;
  const MaskOf<T> small = angle < 1e-3;
  if (!lanes::all_of(small)) {
    alignas(32) Real cl[4], sl[4];
    for (int l = 0; l < lanes::width(angle); ++l) {
      const Real a = lanes::lane(angle, l);
      cl[l] = lanes::lane(c, l), sl[l] = lanes::lane(s_over_angle, l);
      if (!(a < 1e-3)) cl[l] = std::cos(0.5 * a), sl[l] = std::sin(0.5 * a) / a;
    }
    c = lanes::from_lanes<T>(cl), s_over_angle = lanes::from_lanes<T>(sl);
  }
  const T x = s_over_angle * w[0], y = s_over_angle * w[1], z = s_over_angle * w[2];
  const T xx = x * x, yy = y * y, zz = z * z, xy = x * y, xz = x * z, yz = y * z;
  const T xc = x * c, yc = y * c, zc = z * c;
  M3<T> R;
  R(0, 0) = 1 - 2 * (yy + zz), R(0, 1) = 2 * (xy - zc), R(0, 2) = 2 * (xz + yc);
  R(1, 0) = 2 * (xy + zc), R(1, 1) = 1 - 2 * (xx + zz), R(1, 2) = 2 * (yz - xc);
  R(2, 0) = 2 * (xz - yc), R(2, 1) = 2 * (yz + xc), R(2, 2) = 1 - 2 * (xx + yy);
  return R;
}

template <class T>
struct RotationSteps {
  M3<T> RT;               // R^T
  MaskOf<T> converged;    // false: no convergence (or a zero or non-finite A): see svd_needed
  MaskOf<T> svd_needed;   // the iteration did not converge, or stalled at tr(R^T A) < 0
  T iterations;
};

// Maximises f(R) = tr(R^T A) over rotations R = R0 exp([w]x). With M = R0^T A and S its
// symmetric part, f = tr M + w . g - w^T H w / 2 + O(w^3), where g = (M32 - M23, M13 - M31,
// M21 - M12) and H = tr(S) I - S: so each step solves H w = g (Newton, quadratic
// convergence; H is positive definite near the maximum, also for a sheet's rank-2 A). Where H
// is not, the step is g / |tr M|, the update of Muller, Bender, Chentanez, Macklin 2016 ("A
// robust method to extract the rotational part of deformations", eq. 7) in the body frame.
// The iterate is R^T, updated as R^T <- D^T R^T (R <- R D, D the step's rotation): each D is
// a rotation to round-off, so R stays one (its error grows like round-off times the square
// root of the steps taken), given that `guess_T` (R0^T) is one. For A = 0 (or not finite)
// R stays the guess and no SVD is asked for.
template <class T>
RotationSteps<T> newton_rotation(const M3<T>& A, const M3<T>& guess_T, int max_iterations) {
  using M = MaskOf<T>;
  RotationSteps<T> out{guess_T, M(), M(), T(0)};
  const T scale = lanes::sqrt(double_dot(A, A));
  const M valid = (scale > 0) & lanes::is_finite(scale);
  M active = valid, converged = M();  // M(): all false
  for (int it = 0; it < max_iterations && lanes::any(active); ++it) {
    const M3<T> Mx = product(out.RT, A);
    const T g[3] = {Mx(2, 1) - Mx(1, 2), Mx(0, 2) - Mx(2, 0), Mx(1, 0) - Mx(0, 1)};
    M3<T> S;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) S(r, c) = 0.5 * (Mx(r, c) + Mx(c, r));
    // A line of particles leaves the rotation about itself free: a tiny regularisation.
    const T t = trace(S) + 1e-12 * scale;
    M3<T> H;  // tr(S) I - S
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H(r, c) = r == c ? t - S(r, c) : -S(r, c);
    // H w = g by the adjugate where H is positive definite (Sylvester: leading minors > 0).
    const T c00 = H(1, 1) * H(2, 2) - H(1, 2) * H(1, 2);
    const T c01 = H(0, 2) * H(1, 2) - H(0, 1) * H(2, 2);
    const T c02 = H(0, 1) * H(1, 2) - H(0, 2) * H(1, 1);
    const T det = (H(0, 0) * c00 + H(0, 1) * c01) + H(0, 2) * c02;
    const T minor2 = H(0, 0) * H(1, 1) - H(0, 1) * H(0, 1);
    const T c11 = H(0, 0) * H(2, 2) - H(0, 2) * H(0, 2);
    const T c12 = H(0, 1) * H(0, 2) - H(0, 0) * H(1, 2);
    const T c22 = minor2;
    const M newton = ((H(0, 0) > 0) & (minor2 > 0)) & (det > 0);
    const T ascent = lanes::abs(trace(Mx)) + 1e-12 * scale;
    // The Newton step adj(H) g / det(H), else g / ascent: one division per component for both.
    const T divisor = select(newton, det, ascent);
    const T w[3] = {select(newton, (c00 * g[0] + c01 * g[1]) + c02 * g[2], g[0]) / divisor,
                    select(newton, (c01 * g[0] + c11 * g[1]) + c12 * g[2], g[1]) / divisor,
                    select(newton, (c02 * g[0] + c12 * g[1]) + c22 * g[2], g[2]) / divisor};
    T angle = lanes::sqrt((w[0] * w[0] + w[1] * w[1]) + w[2] * w[2]);
    out.iterations = select(active, T(it + 1), out.iterations);
    active = active & lanes::is_finite(angle);  // a lane that blew up stops where it was
    const M big = angle > 1;  // far from the maximum: a bounded step
    const T shrink = 1 / angle;
    T back[3];  // -w, as D^T = D(-w)
    for (int c = 0; c < 3; ++c) back[c] = -select(big, w[c] * shrink, w[c]);
    angle = select(big, T(1), angle);
    const M3<T> next = product(rotation_of(back, angle), out.RT);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.RT(r, c) = select(active, next(r, c), out.RT(r, c));
    const M done = active & (angle < kConvergedStep);
    converged = converged | done;
    active = active & !done;
  }
  // tr(R^T A) < 0: a stall 180 degrees from the answer.
  T flip = out.RT(0, 0) * A(0, 0);
  for (int k = 1; k < 9; ++k) flip = flip + out.RT(k / 3, k % 3) * A(k % 3, k / 3);
  out.converged = converged;
  out.svd_needed = valid & ((!converged) | (flip < 0));
  return out;
}

// One particle's material, as the update reads it.
template <class T>
struct Material {
  T lambda, mu;        // Lame parameters, Pa
  T damping_time;      // s (0: none)
  T hourglass_k;       // hourglass E, Pa
  T volume;            // V, m^3
};

template <class T>
struct State {
  M3<T> grad_u, grad_v, strain, stress;
  T energy, damping_power, strain_rate;
  M3<T> stress_term;  // Q = R sigma L
  M3<T> predictor;    // k P = k R (I + grad u + t_d grad v)
};

// Hooke's law sigma = lambda tr(eps) I + 2 mu eps.
template <class T>
M3<T> hooke(const T& lambda, const T& mu, const M3<T>& eps) {
  const T diagonal = lambda * trace(eps), shear = 2 * mu;
  M3<T> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = r == c ? diagonal + shear * eps(r, c) : shear * eps(r, c);
  return out;
}

// From R^T, the sums C_x = sum_j V_j (W'/r) x_ji X_ji^T and C_v (v_ji for x_ji), the
// correction L and the reference projector B L^T: the corotated gradient (Becker eq. 8)
// grad u = sum_j V_j (R^T x_ji - X_ji) g_ij^T with g_ij = -(W'/r) L X_ji, that is
// -R^T C_x L^T - B L^T, grad v likewise, and what follows from them.
// (Written into `st`: the state is a few kilobytes of lanes, and a returned copy showed.)
template <class T>
void corotated_state(const M3<T>& RT, const M3<T>& Cx, const M3<T>& Cv, const M3<T>& L, const M3<T>& projector,
                     const Material<T>& e, State<T>& st) {
  const M3<T> LT = transposed(L);
  const M3<T> gu = product(product(RT, Cx), LT), gv = product(product(RT, Cv), LT);
  M3<T> rate;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      st.grad_u(r, c) = -gu(r, c) - projector(r, c);
      st.grad_v(r, c) = -gv(r, c);
    }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      st.strain(r, c) = 0.5 * (st.grad_u(r, c) + st.grad_u(c, r));
      rate(r, c) = 0.5 * (st.grad_v(r, c) + st.grad_v(c, r));
    }
  const M3<T> elastic = hooke(e.lambda, e.mu, st.strain);
  const M3<T> damping_unit = hooke(e.lambda, e.mu, rate);  // times t_d: the damping stress
  M3<T> damping;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      damping(r, c) = e.damping_time * damping_unit(r, c);
      st.stress(r, c) = elastic(r, c) + damping(r, c);
    }
  st.energy = 0.5 * e.volume * double_dot(st.strain, elastic);
  st.damping_power = e.volume * double_dot(rate, damping);
  st.strain_rate = lanes::sqrt(double_dot(rate, rate));
  const M3<T> R = transposed(RT);
  st.stress_term = product(product(R, st.stress), L);
  M3<T> deformation;  // I + grad u + t_d grad v
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      deformation(r, c) = ((r == c ? T(1) : T(0)) + st.grad_u(r, c)) + e.damping_time * st.grad_v(r, c);
  const M3<T> P = product(R, deformation);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) st.predictor(r, c) = e.hourglass_k * P(r, c);
}

}  // namespace sph::corotated
