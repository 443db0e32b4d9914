#include "common/particles.h"

namespace sph {

Index ParticleSet::add(const Vec3& x, const Vec3& v, Real m, std::int32_t mat, std::uint8_t flag_bits) {
  const Index i = static_cast<Index>(size());
  position.push_back(x);
  velocity.push_back(v);
  velocity_eval.push_back(v);
  acceleration.push_back(Vec3::Zero());
  mass.push_back(m);
  density.push_back(0);
  pressure.push_back(0);
  material.push_back(mat);
  id.push_back(next_id++);
  flags.push_back(flag_bits | kNeedsStart);
  for (auto& [name, values] : attributes) values.push_back(0);
  return i;
}

namespace {
template <class T>
void compact_array(std::vector<T>& a, const std::vector<std::uint8_t>& keep) {
  std::size_t w = 0;
  for (std::size_t r = 0; r < a.size(); ++r)
    if (keep[r]) a[w++] = a[r];
  a.resize(w);
}
}  // namespace

std::vector<Index> ParticleSet::compact(const std::vector<std::uint8_t>& keep) {
  std::vector<Index> old_to_new(size(), -1);
  Index w = 0;
  for (std::size_t r = 0; r < size(); ++r)
    if (keep[r]) old_to_new[r] = w++;
  compact_array(position, keep);
  compact_array(velocity, keep);
  compact_array(velocity_eval, keep);
  compact_array(acceleration, keep);
  compact_array(mass, keep);
  compact_array(density, keep);
  compact_array(pressure, keep);
  compact_array(material, keep);
  compact_array(id, keep);
  compact_array(flags, keep);
  for (auto& [name, values] : attributes) compact_array(values, keep);
  return old_to_new;
}

namespace {
template <class T>
void permute_array(std::vector<T>& a, const std::vector<Index>& new_to_old, std::vector<T>& scratch) {
  const Index n = static_cast<Index>(new_to_old.size());
  scratch.resize(n);
#pragma omp parallel for schedule(static) if (n > 4096)
  for (Index k = 0; k < n; ++k) scratch[k] = a[new_to_old[k]];
  a.swap(scratch);
}
}  // namespace

void ParticleSet::permute(const std::vector<Index>& new_to_old) {
  if (new_to_old.size() != size()) throw std::invalid_argument("ParticleSet::permute: wrong size");
  std::vector<Vec3> v3;
  permute_array(position, new_to_old, v3);
  permute_array(velocity, new_to_old, v3);
  permute_array(velocity_eval, new_to_old, v3);
  permute_array(acceleration, new_to_old, v3);
  std::vector<Real> r;
  permute_array(mass, new_to_old, r);
  permute_array(density, new_to_old, r);
  permute_array(pressure, new_to_old, r);
  for (auto& [name, values] : attributes) permute_array(values, new_to_old, r);
  std::vector<std::int32_t> m;
  permute_array(material, new_to_old, m);
  std::vector<ParticleId> ids;
  permute_array(id, new_to_old, ids);
  std::vector<std::uint8_t> f;
  permute_array(flags, new_to_old, f);
}

void ParticleSet::reserve(std::size_t n) {
  position.reserve(n);
  velocity.reserve(n);
  velocity_eval.reserve(n);
  acceleration.reserve(n);
  mass.reserve(n);
  density.reserve(n);
  pressure.reserve(n);
  material.reserve(n);
  id.reserve(n);
  flags.reserve(n);
}

}  // namespace sph
