#include "common/colliders.h"

#include <algorithm>
#include <cmath>

namespace sph {

namespace {
Real point_segment_distance(const Vec3& p, const Vec3& a, const Vec3& b, Vec3& normal) {
  const Vec3 ab = b - a;
  const Real len2 = ab.squaredNorm();
  const Real t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, Real(0), Real(1)) : Real(0);
  const Vec3 d = p - (a + t * ab);
  const Real r = d.norm();
  normal = r > 0 ? Vec3(d / r) : Vec3(0, 0, 1);
  return r;
}
}  // namespace

Real collider_signed_distance(const ColliderDesc& c, const Vec3& p, Vec3& normal) {
  switch (c.type) {
    case ColliderDesc::Type::Plane:
      normal = c.normal.normalized();
      return (p - c.point).dot(normal);
    case ColliderDesc::Type::Sphere: {
      const Vec3 d = p - c.center;
      const Real r = d.norm();
      normal = r > 0 ? Vec3(d / r) : Vec3(0, 0, 1);
      return r - c.radius;
    }
    case ColliderDesc::Type::Capsule:
      return point_segment_distance(p, c.a, c.b, normal) - c.radius;
    case ColliderDesc::Type::Box: {
      const Vec3 centre = 0.5 * (c.min + c.max), half = 0.5 * (c.max - c.min);
      const Vec3 q = (p - centre).cwiseAbs() - half;
      if ((q.array() > 0).any()) {  // outside: distance to the nearest point of the box
        const Vec3 outside = q.cwiseMax(0.0);
        Vec3 d = outside;
        for (int k = 0; k < 3; ++k) d[k] = std::copysign(d[k], p[k] - centre[k]);
        const Real r = outside.norm();
        normal = d / r;
        return r;
      }
      int axis = 0;  // inside: leave through the nearest face
      for (int k = 1; k < 3; ++k)
        if (q[k] > q[axis]) axis = k;
      normal = Vec3::Zero();
      normal[axis] = p[axis] >= centre[axis] ? 1 : -1;
      return q[axis];
    }
  }
  normal = Vec3(0, 0, 1);
  return 1e30;
}

Vec3 Colliders::contact_acceleration(const ColliderDesc& c, std::int32_t material, const Vec3& x, const Vec3& v,
                                     Real dt) const {
  const bool solid = static_cast<std::size_t>(material) < material_is_solid.size() && material_is_solid[material];
  const Real shell = 2 * particle_radius + (solid ? c.roughness * sim_scale : Real(0));
  Vec3 nrm;
  const Real d = shell - collider_signed_distance(c, x, nrm) * sim_scale;
  if (d <= 0) return Vec3::Zero();
  const Real k = c.stiffness.value_or(default_stiffness), damp = c.damping.value_or(default_damping);
  const Real an = k * d - damp * v.dot(nrm);
  if (an <= 0) return Vec3::Zero();
  Vec3 a = an * nrm;
  if (c.friction > 0) {
    const Vec3 vt = v - v.dot(nrm) * nrm;
    const Real speed = vt.norm();
    if (speed > 0) a -= std::min(c.friction * an, speed / dt) * (vt / speed);
  }
  return a;
}

void Colliders::apply(ParticleSet& p, Real dt) const {
  if (list.empty()) return;
  const Index n = static_cast<Index>(p.size());
#pragma omp parallel for schedule(static)
  for (Index i = 0; i < n; ++i) {
    if (p.flags[i] & (kFixed | kKinematic)) continue;
    Vec3 a = Vec3::Zero();
    for (const auto& c : list) a += contact_acceleration(c, p.material[i], p.position[i], p.velocity_eval[i], dt);
    p.acceleration[i] += a;
  }
}

Vec3 Colliders::load(const ParticleSet& p, std::size_t c, Real dt, std::int32_t material) const {
  Vec3 f = Vec3::Zero();  // serial, in particle order
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & (kFixed | kKinematic)) continue;
    if (material >= 0 && p.material[i] != material) continue;
    f -= p.mass[i] * contact_acceleration(list[c], p.material[i], p.position[i], p.velocity_eval[i], dt);
  }
  return f;
}

}  // namespace sph
