#include "fracture/fibres.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "common/kernels.h"

namespace sph {

void register_fibre_fields(MaterialRegistry& registry) {
  auto s = std::make_shared<Schema>();
  s->field({.name = "field", .type = FieldType::String, .default_value = "uniform",
            .choices = {"uniform", "radial", "around_axis", "surface_tangent"},
            .description = "uniform: along direction; radial: away from center; around_axis: circles around "
                           "the axis through center (a fruit's peel, a muscle wrapped round a bone); "
                           "surface_tangent: direction projected onto the tangent plane of the body's surface "
                           "nearest each particle (a peel's meridians for direction along its axis)"});
  s->field({.name = "direction", .type = FieldType::Vec3, .default_value = nlohmann::json::array({1, 0, 0}),
            .description = "uniform field: the fibre direction; surface_tangent: the direction projected onto the "
                           "surface (nonzero)"});
  s->field({.name = "center", .type = FieldType::Vec3, .default_value = nlohmann::json::array({0, 0, 0}),
            .unit = "scene", .description = "radial and around_axis fields: the centre, or a point on the axis"});
  s->field({.name = "axis", .type = FieldType::Vec3, .default_value = nlohmann::json::array({0, 0, 1}),
            .description = "around_axis field: the axis (nonzero)"});
  s->field({.name = "update", .type = FieldType::String, .default_value = "deformation",
            .choices = {"rotation", "deformation"},
            .description = "rotation: phi = R theta (paper eq. 5); deformation: phi = F theta / |F theta| (a "
                           "material line, exact under shear)"});
  s->field({.name = "penalty", .type = FieldType::Number, .default_value = 0.0, .min = 0.0, .max = 1.0,
            .description = "beta (paper eq. 6): 0 the tear follows the fibres, 1 it ignores them"});
  s->field({.name = "reference_rate", .type = FieldType::Number, .default_value = 0.0, .min = 0.0, .unit = "1/s",
            .description = "strain rate at which beta has risen half-way to 1 (0: beta ignores the rate)"});
  s->field({.name = "rate_exponent", .type = FieldType::Number, .default_value = 1.0, .min = 1.0, .max = 16.0,
            .description = "steepness n of the rate map: beta + (1 - beta) q^n / (1 + q^n), q = rate / "
                           "reference_rate"});
  s->field({.name = "rate_time", .type = FieldType::Number, .default_value = 0.0, .min = 0.0, .unit = "s",
            .description = "time constant of the running mean of the strain rate that beta reads (0: this "
                           "step's rate)"});
  s->field({.name = "tau_along", .type = FieldType::Number, .min = 0.0, .min_exclusive = true, .unit = "Pa",
            .description = "strength against splitting between fibres (a crack plane holding the fibre); "
                           "absent: the tearing threshold",
            .optional = true});
  s->field({.name = "tau_across", .type = FieldType::Number, .min = 0.0, .min_exclusive = true, .unit = "Pa",
            .description = "strength against cutting through the fibres (crack normal along them); absent: the "
                           "tearing threshold",
            .optional = true});
  registry.add_field("elastic", {.name = "fibres", .type = FieldType::Object,
                                 .description = "fibres that steer the tear (paper section 3.2)", .optional = true,
                                 .schema = s});
}

bool has_fibres(const nlohmann::json& params) { return params.contains("fibres"); }

FibreParams fibre_params(const nlohmann::json& params) {
  const nlohmann::json& f = params.at("fibres");
  FibreParams p;
  const std::string field = f.at("field").get<std::string>();
  p.field = field == "radial"            ? FibreParams::Field::Radial
            : field == "around_axis"     ? FibreParams::Field::AroundAxis
            : field == "surface_tangent" ? FibreParams::Field::SurfaceTangent
                                         : FibreParams::Field::Uniform;
  p.direction = json_to_vec3(f.at("direction"));
  p.center = json_to_vec3(f.at("center"));
  p.axis = json_to_vec3(f.at("axis"));
  p.update = f.at("update").get<std::string>() == "rotation" ? FibreParams::Update::Rotation
                                                             : FibreParams::Update::Deformation;
  p.penalty = f.at("penalty").get<Real>();
  p.reference_rate = f.at("reference_rate").get<Real>();
  p.rate_time = f.at("rate_time").get<Real>();
  p.rate_exponent = f.at("rate_exponent").get<Real>();
  if (f.contains("tau_along")) p.tau_along = f.at("tau_along").get<Real>();
  if (f.contains("tau_across")) p.tau_across = f.at("tau_across").get<Real>();
  return p;
}

Vec3 fibre_direction(const FibreParams& p, const Vec3& x) {
  Vec3 d = p.direction;
  if (p.field == FibreParams::Field::Radial) d = x - p.center;
  if (p.field == FibreParams::Field::AroundAxis) d = p.axis.cross(x - p.center);
  if (!(d.norm() > 1e-12)) d = p.axis;  // on the centre or the axis
  return d.normalized();
}

std::vector<Vec3> surface_normals(const std::vector<Vec3>& x, const std::vector<Real>& h, const ReferencePairs& pairs) {
  const std::size_t n = x.size();
  std::vector<Vec3> normal(n, Vec3::Zero());
  std::vector<Index> source(n, -1);  // the surface slot whose normal a slot takes
  std::vector<Index> layer, next;
  for (std::size_t s = 0; s < n; ++s) {
    const CubicSplineKernel kernel(h[s]);
    Vec3 gradient = Vec3::Zero();
    Real weight = 0;
    for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k) {
      const Vec3 d = x[s] - x[pairs.other_slot[k]];
      const Real w = kernel.value(d.norm());
      gradient += w * d, weight += w;
    }
    if (weight > 0 && gradient.norm() >= 0.1 * h[s] * weight) {
      normal[s] = gradient.normalized();
      source[s] = static_cast<Index>(s);
      layer.push_back(static_cast<Index>(s));
    }
  }
  // A lattice body's surface is stepped: smooth the normals over neighbouring surface slots
  // (two passes reach about three spacings) so they follow the shape, not its steps.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Vec3> smoothed(normal);
    for (Index s : layer)
      for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k)
        if (source[pairs.other_slot[k]] >= 0) smoothed[s] += normal[pairs.other_slot[k]];
    for (Index s : layer) normal[s] = smoothed[s].norm() > 0 ? Vec3(smoothed[s].normalized()) : normal[s];
  }
  // Inward, a layer at a time; each slot reached takes, of the sources its reached partners
  // carry, the one nearest to it (ties to the smaller slot, for a result that does not
  // depend on the visiting order).
  while (!layer.empty()) {
    next.clear();
    for (Index s : layer)
      for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k)
        if (source[pairs.other_slot[k]] < 0) next.push_back(pairs.other_slot[k]);
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    std::vector<Index> chosen(next.size(), -1);
    for (std::size_t q = 0; q < next.size(); ++q) {
      const Index t = next[q];
      Real best = std::numeric_limits<Real>::infinity();
      for (std::uint32_t k = pairs.offset[t]; k < pairs.end[t]; ++k) {
        const Index src = source[pairs.other_slot[k]];
        if (src < 0) continue;
        const Real d = (x[src] - x[t]).squaredNorm();
        if (d < best || (d == best && src < chosen[q])) best = d, chosen[q] = src;
      }
    }
    for (std::size_t q = 0; q < next.size(); ++q) source[next[q]] = chosen[q], normal[next[q]] = normal[chosen[q]];
    layer.swap(next);
  }
  return normal;
}

Vec3 surface_tangent_fibre(const Vec3& direction, const Vec3& normal) {
  if (!(normal.norm() > 0)) return direction.normalized();
  const Vec3 n = normal.normalized();
  const Vec3 tangent = direction - direction.dot(n) * n;
  return tangent.norm() > 1e-9 * direction.norm() ? Vec3(tangent.normalized()) : n.unitOrthogonal();
}

Vec3 update_fibre(FibreParams::Update update, const Mat3& R, const Mat3& F, const Vec3& theta, const Vec3& previous) {
  Vec3 phi = R * theta;  // paper eq. 5
  if (update == FibreParams::Update::Deformation) {
    const Vec3 line = F * theta;  // a material line element, pushed forward
    const Real length = line.norm();
    // A torn neighbourhood can leave F degenerate along theta; keep the rotated fibre there.
    if (length > 1e-3 && std::isfinite(length)) phi = line / length;
  }
  if (phi.dot(previous) < 0) phi = -phi;  // sign irrelevant: keep it continuous
  return phi;
}

Real effective_penalty(Real penalty, Real strain_rate, Real reference_rate, Real exponent) {
  if (!(reference_rate > 0)) return penalty;
  if (exponent == 1) return penalty + (1 - penalty) * strain_rate / (strain_rate + reference_rate);
  const Real qn = std::pow(std::max<Real>(strain_rate, 0) / reference_rate, exponent);
  return penalty + (1 - penalty) * (std::isfinite(qn) ? qn / (1 + qn) : 1);
}

Real average_strain_rate(Real mean, Real rate, Real dt, Real rate_time) {
  if (!(rate_time > 0)) return rate;
  return mean + dt / (rate_time + dt) * (rate - mean);
}

Vec3 steer_crack_normal(const Vec3& a, const Vec3& phi, Real beta) {
  if (beta >= 1) return a;
  const Vec3 steered = a - (1 - beta) * a.dot(phi) * phi;  // paper eq. 6'
  const Real n = steered.norm();
  return n > 1e-6 ? Vec3(steered / n) : a;
}

CrackPlane crack_plane(const Mat3& stress, Real v, const Vec3& e, const Vec3& fibre, Real tau_along, Real tau_across) {
  CrackPlane principal;
  principal.traction = v;
  principal.normal = e;
  if (tau_along == tau_across) {
    principal.threshold = tau_along;
    principal.ratio = v / tau_along;
    return principal;
  }
  // Blend law: cos^2 of the angle between the crack normal and the fibre weighs tau_across.
  const Real c2 = std::min<Real>(1, e.dot(fibre) * e.dot(fibre));
  principal.threshold = tau_across * c2 + tau_along * (1 - c2);
  principal.ratio = v / principal.threshold;
  // Planes holding the fibre: normals n in the plane orthogonal to it; the largest n.sigma.n
  // there is the largest eigenvalue of sigma restricted to that plane.
  const Vec3 u = fibre.unitOrthogonal(), w = fibre.cross(u);
  Eigen::Matrix2d s2;
  s2 << u.dot(stress * u), u.dot(stress * w), w.dot(stress * u), w.dot(stress * w);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(s2);
  CrackPlane split;
  split.traction = eig.eigenvalues()[1];
  split.threshold = tau_along;
  split.ratio = split.traction / tau_along;
  split.normal = (eig.eigenvectors()(0, 1) * u + eig.eigenvectors()(1, 1) * w).normalized();
  split.principal = false;
  return split.ratio > principal.ratio ? split : principal;
}

}  // namespace sph
