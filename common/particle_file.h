// Particle files: a body in a scene can load its particles from a CSV or PLY file.
//
// CSV: a header row naming the columns, then one row per particle. Columns x, y, z are
// required (any order); an optional `material` column holds a material name per particle;
// every other column is a numeric attribute. Fields are separated by commas and trimmed of
// spaces (no quoting). Blank lines and lines starting with '#' are skipped. A header with
// no rows is a valid file of zero particles. NaN and infinity are rejected.
//
// PLY: ascii, binary_little_endian or binary_big_endian; the vertex element must have
// x, y, z (any numeric type); every other scalar vertex property becomes an attribute.
//
// Errors throw sph::InputError(path, "line L, column C (NAME): ...") or, for PLY,
// "vertex K, property NAME: ...".
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/types.h"

namespace sph::io {

struct ParticleFileData {
  std::vector<Vec3> positions;                            // scene units
  std::vector<std::string> material;                      // empty, or one material name per particle
  std::map<std::string, std::vector<double>> attributes;  // every other numeric column

  std::size_t size() const { return positions.size(); }
};

ParticleFileData read_particle_file(const std::string& path);  // by extension: .csv or .ply
ParticleFileData read_particle_csv(const std::string& path);
ParticleFileData read_particle_ply(const std::string& path);

}  // namespace sph::io
