// Particles to a closed surface with OpenVDB: each group of particles (a torn piece, or the
// particles of one material that belong to no piece, such as a fluid) is rasterised as spheres
// into a narrow-band level set, smoothed, pulled in to where the body's boundary lies (half a
// spacing outside the outer particles, since each particle stands for a cube of one spacing),
// and meshed. Groups are meshed apart, so two pieces torn from one body give two surfaces even
// while they are still close.
#pragma once

#include "common/frame_io.h"
#include "surface/mesh.h"

namespace sph::surface {

struct SurfaceOptions {
  double spacing = 0;         // the particles' spacing, scene units (required, > 0)
  double voxel = 1.0 / 3;     // voxel size, in spacings (0.5 loses 8% of a small body)
  double sphere_radius = 1.0; // radius of each particle's sphere, in spacings (>= 0.87 leaves no holes)
  int smoothing = 1;          // Gaussian filter passes (each takes 2 to 4% off a small body)
  double adaptivity = 0;      // OpenVDB's mesh adaptivity, 0 (uniform) to 1 (fewest polygons)
};

struct SurfaceStats {
  std::size_t groups = 0;     // level sets built
  std::size_t components = 0; // connected pieces of the mesh
  bool closed = false;
};

// Throws std::invalid_argument for options out of range.
void check(const SurfaceOptions& options);

// The surface of `points` (3 per particle, scene units) as one group; vertex_particle refers
// to indices into `points`.
TriangleMesh surface_of_points(const std::vector<double>& points, const SurfaceOptions& options);

// The surface of a frame: groups by the `piece` array where a particle has one (>= 0), else by
// `material`; particles with a non-finite position are left out.
TriangleMesh surface_of_frame(const io::Frame& frame, const SurfaceOptions& options, SurfaceStats* stats = nullptr);

}  // namespace sph::surface
