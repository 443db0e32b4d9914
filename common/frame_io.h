// Output frames: one snapshot of the particles (points + per-particle arrays) written as
// VTK XML PolyData (.vtp) or binary PLY (.ply), and the ParaView collection (frames.pvd)
// that lists the frames with their times.
//
// Every writer is atomic: it writes PATH.tmp and renames it to PATH, so a file under its
// final name is always complete. Readers throw sph::InputError on malformed input.
//
// VTP layout (what write_vtp writes and read_vtp expects):
//   <VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">
//   FieldData: one Float64 "TimeValue" tuple (the frame time, read by ParaView too);
//   one Piece: PointData (every array; Float64 or Int64), Points (Float64 x 3),
//   Verts (Int64 connectivity 0..n-1 and offsets 1..n: one vertex cell per point, so
//   ParaView draws points). All data appended raw: each block is a UInt64 byte count
//   followed by the bytes; `offset` counts from the byte after the '_' marker.
//
// PLY layout: binary_little_endian 1.0, one `vertex` element, properties
//   double x, y, z; then every array in order, a 3-component array NAME as NAME_x NAME_y
//   NAME_z. Real arrays are `double`. Integer arrays are also stored as `double` (PLY has
//   no 64-bit integer type and readers such as ParaView reject unknown types; a double
//   holds every integer up to 2^53 exactly, the writer refuses larger ones) and are marked
//   by a header line `comment sph_integer NAME` so read_ply gives them back as integers.
//   The time is the header line `comment TimeValue T` (shortest round-trip decimal).
//   read_ply also reads ascii and big-endian PLY from other tools: properties of integer
//   PLY types become integer arrays, consecutive NAME_x NAME_y NAME_z become a vector.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/types.h"

namespace sph::io {

// One per-particle array of a frame.
struct FrameArray {
  std::string name;            // "velocity", "density", "pressure", "material", "id", ...
  int components = 1;          // 1 or 3
  bool integer = false;        // true: values in `ints` (Int64 in VTP), else `reals` (Float64)
  std::vector<double> reals;   // size n * components (interleaved xyz for vectors)
  std::vector<std::int64_t> ints;

  std::size_t value_count() const { return integer ? ints.size() : reals.size(); }
};

struct Frame {
  double time = 0;                 // simulated seconds
  std::vector<double> points;      // 3n, scene units, interleaved xyz
  std::vector<FrameArray> arrays;

  std::size_t size() const { return points.size() / 3; }
  const FrameArray* find(const std::string& name) const;  // nullptr if absent
  // Throws std::invalid_argument unless every array has a name, 1 or 3 components and
  // size() * components values (the writers call it).
  void check() const;
};

void write_vtp(const std::string& path, const Frame& f);
Frame read_vtp(const std::string& path);

void write_ply(const std::string& path, const Frame& f);
Frame read_ply(const std::string& path);

// By extension: ".vtp" or ".ply" (anything else: std::invalid_argument / InputError).
void write_frame(const std::string& path, const Frame& f);
Frame read_frame(const std::string& path);

// frames.pvd: a ParaView collection listing each frame file (path relative to the .pvd)
// with its time.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& time_and_file);
std::vector<std::pair<double, std::string>> read_pvd(const std::string& path);

// The vertex element of any PLY file (ascii, binary little or big endian), one column per
// scalar property in header order; list properties are skipped. Integer PLY types fill
// `ints`, float types fill `reals`. Shared by read_ply and the particle-file reader.
struct PlyColumn {
  std::string name;
  bool integer = false;
  std::vector<double> reals;
  std::vector<std::int64_t> ints;
};
struct PlyVertices {
  std::size_t count = 0;
  std::vector<std::string> comments;  // text after "comment " on each comment line
  std::vector<PlyColumn> columns;
  const PlyColumn* find(const std::string& name) const;
};
PlyVertices read_ply_vertices(const std::string& path);

// Writes `bytes` to path + ".tmp", then renames it to `path`. On failure removes the
// temporary file and throws std::runtime_error naming the path; `path` is untouched.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace sph::io
