// Reference neighbourhoods of the elastic particles (Becker 2009: built once, in the rest
// state), stored symmetrically: each pair once, reached from both ends through per-particle
// lists of pair ids. Capping a neighbourhood at the nearest N makes j in N(i) without i in
// N(j); keeping only one direction would break momentum conservation, so the pair set is the
// union of both directions.
#pragma once

#include <vector>

#include "common/types.h"

namespace sph {

struct ElasticPair {
  Index a = 0, b = 0;  // elastic slots, a < b when built
};

struct ReferencePairs {
  std::vector<ElasticPair> pairs;    // ordered by (a, b) when built
  // Per slot s: its pair ids are pair_ids[offset[s] .. end[s]). A slot's list may end before
  // the next one starts (offset[s + 1]): a pair that goes is taken out of its two ends'
  // lists in place, without moving any other slot's list.
  std::vector<std::uint32_t> offset;
  std::vector<std::uint32_t> end;
  std::vector<Index> pair_ids;       // ascending within each slot
  std::vector<Index> other_slot;     // same layout: the other end of each of those pairs

  std::size_t slots() const { return end.size(); }
  // The other end of pair k seen from slot s.
  Index other(Index k, Index s) const { return pairs[k].a == s ? pairs[k].b : pairs[k].a; }
  // Rebuilds offset, end, pair_ids and other_slot from `pairs` for `slots` slots (each list
  // ending where the next starts).
  void rebuild_lists(std::size_t slots);
};

template <class Archive>
void state_fields(Archive& a, ElasticPair& p) {
  a(p.a), a(p.b);
}
template <class Archive>
void state_fields(Archive& a, ReferencePairs& r) {
  a(r.pairs), a(r.offset), a(r.end), a(r.pair_ids), a(r.other_slot);
}

// Pairs of slots within distance h (strictly) of each other at `reference` (metres) that
// share a `group` (a body: separate bodies are never glued together), and, when `support`
// is given, closer than the smaller support of the two. Each slot keeps its nearest `cap`
// candidates (0: all), nearer first and, among equally distant ones (to 1e-9 of h), the
// smaller persistent `id`; the pairs are the union of those choices.
ReferencePairs build_reference_pairs(const std::vector<Vec3>& reference, const std::vector<std::int32_t>& group,
                                     const std::vector<ParticleId>& id, Real h, int cap,
                                     const std::vector<Real>& support = {});

}  // namespace sph
