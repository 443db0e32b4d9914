// Filling a shape with particles on a cubic lattice.
#pragma once

#include <cstdint>
#include <vector>

#include "common/shapes.h"
#include "common/types.h"

namespace sph {

// Cubic lattice with particles at cell centres: x = lo + (k + 1/2) spacing per axis, lo the
// shape's bounding-box corner, keeping the centres inside the shape (boundary included).
// A box whose sides are multiples of the spacing is thus filled half a spacing in from each
// face, n = side / spacing particles per axis. Order: x fastest, then y, then z.
// Optional jitter moves each kept particle by a uniform offset in [-jitter/2, jitter/2)
// spacing per axis (the inside test uses the unjittered centre, so the count does not depend
// on the seed), drawn in particle order x, y, z from std::mt19937_64(seed) through
// unit_uniform (portable across standard libraries).
// Throws std::invalid_argument for spacing <= 0 or jitter outside [0, 1).
std::vector<Vec3> fill_lattice(const Shape& shape, Real spacing, Real jitter, std::uint64_t seed);

// Cheap upper bound on the count fill_lattice would produce (the candidate lattice points in
// the bounding box), so a 10^10 typo is refused before allocating. Saturates at UINT64_MAX.
std::uint64_t lattice_upper_bound(const Shape& shape, Real spacing);

// Uniform double in [0, 1) from the top 53 bits of a 64-bit random word.
inline Real unit_uniform(std::uint64_t bits) { return static_cast<Real>(bits >> 11) * 0x1.0p-53; }

}  // namespace sph
