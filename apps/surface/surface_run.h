// `sph surface RUN_DIR` (and `sph run --surface`): the surface of every frame of a finished
// run, as RUN_DIR/surfaces/surface_NNNNNN.obj (or .ply), numbered as the frames are.
#pragma once

#include <optional>
#include <string>

#include "surface/particle_surface.h"
#include "surface/run_info.h"

namespace sph::surface {

// What the command line sets; anything left empty comes from the scene's output.surface
// block, then from SurfaceOptions' defaults.
struct SurfaceOverrides {
  std::optional<std::string> format;  // "obj" or "ply"
  std::optional<double> voxel, sphere_radius, adaptivity;
  std::optional<int> smoothing;
};

// The options for a run: spacing from the run's scene, the rest from the scene's
// output.surface block and then `overrides`. Throws sph::InputError when the run gives no
// spacing, std::invalid_argument for values out of range.
SurfaceOptions surface_options(const RunInfo& info, const SurfaceOverrides& overrides);
std::string surface_format(const RunInfo& info, const SurfaceOverrides& overrides);

// The surface file of a frame file: frames/frame_000120.vtp -> surfaces/surface_000120.obj.
std::string surface_path_for(const std::string& run_dir, const std::string& frame_file, const std::string& format);

// Returns an exit code (0; 1 on failure; 2 for a folder that is not a run or bad options).
int surface_command(const std::string& run_dir, const SurfaceOverrides& overrides, bool progress);

}  // namespace sph::surface
