#include "elastic/reference_pairs.h"

#include <algorithm>
#include <cmath>

#include "common/spatial_hash.h"

namespace sph {

void ReferencePairs::rebuild_lists(std::size_t slots) {
  offset.assign(slots + 1, 0);
  for (const auto& p : pairs) {
    ++offset[p.a + 1];
    ++offset[p.b + 1];
  }
  for (std::size_t s = 0; s < slots; ++s) offset[s + 1] += offset[s];
  pair_ids.resize(offset[slots]);
  other_slot.resize(offset[slots]);
  std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
  for (std::size_t k = 0; k < pairs.size(); ++k) {  // ascending k: each list comes out sorted
    other_slot[fill[pairs[k].a]] = pairs[k].b;
    pair_ids[fill[pairs[k].a]++] = static_cast<Index>(k);
    other_slot[fill[pairs[k].b]] = pairs[k].a;
    pair_ids[fill[pairs[k].b]++] = static_cast<Index>(k);
  }
  end.assign(offset.begin() + 1, offset.end());
}

ReferencePairs build_reference_pairs(const std::vector<Vec3>& reference, const std::vector<std::int32_t>& group,
                                     const std::vector<ParticleId>& id, Real h, int cap,
                                     const std::vector<Real>& support) {
  ReferencePairs out;
  const std::size_t n = reference.size();
  if (n == 0) {
    out.rebuild_lists(0);
    return out;
  }
  Vec3 lo = reference[0], hi = reference[0];
  for (const auto& x : reference) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  SpatialHash hash;
  hash.configure(lo, hi, h);
  hash.build(reference);
  NeighbourList list;
  build_neighbour_list(hash, reference, h, list);

  std::vector<std::pair<Index, Index>> chosen;
  struct Candidate {
    std::int64_t distance_key;
    ParticleId id;
    Index slot;
  };
  std::vector<Candidate> candidates;
  for (std::size_t s = 0; s < n; ++s) {
    candidates.clear();
    for (std::uint32_t k = list.offset[s]; k < list.offset[s + 1]; ++k) {
      const Index t = list.index[k];
      if (group[t] != group[s]) continue;
      if (!support.empty() && !(list.distance[k] < std::min(support[s], support[t]))) continue;
      // Distances equal to 1e-9 h are ties: a lattice's shells come out of the filling with
      // rounding noise, and the id (not that noise) must decide which of a shell are kept.
      candidates.push_back({std::llround(list.distance[k] / h * 1e9), id[t], t});
    }
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
      return x.distance_key != y.distance_key ? x.distance_key < y.distance_key : x.id < y.id;
    });
    const std::size_t keep = cap > 0 ? std::min<std::size_t>(cap, candidates.size()) : candidates.size();
    for (std::size_t k = 0; k < keep; ++k) {
      const Index a = static_cast<Index>(s), b = candidates[k].slot;
      chosen.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  out.pairs.reserve(chosen.size());
  for (const auto& [a, b] : chosen) out.pairs.push_back({a, b});
  out.rebuild_lists(n);
  return out;
}

}  // namespace sph
