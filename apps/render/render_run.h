// `sph render RUN_DIR` (and `sph run --render`): draws every frame of a finished run with
// the offscreen renderer, as RUN_DIR/frames/frame_NNNNNN.png beside each particle frame, and
// RUN_DIR/run.mp4 when ffmpeg is installed. Particles, or their surface (apps/surface).
#pragma once

#include <optional>
#include <string>

#include "render/colour_map.h"
#include "common/types.h"
#include "surface/surface_run.h"

namespace sph::render {

// What the command line sets. Anything left empty comes from the scene's output.render block
// (camera eye and target, colour, width, height, box, surface), then from the defaults: colour
// by material, 960 x 540, a camera fitted to the first frame's particles, the box drawn.
struct RenderOptions {
  std::optional<ColourMode> colour;
  std::optional<int> width, height;
  std::optional<Vec3> eye, target;
  std::optional<bool> box;
  std::optional<bool> surface;           // draw the surface instead of the particles
  surface::SurfaceOverrides surface_options;
  bool video = true;                     // run.mp4 when ffmpeg is on the PATH
  bool progress = true;
};

// Returns an exit code (0, or 2 for a folder that is not a run or bad settings); messages on
// standard error.
int render_command(const std::string& run_dir, const RenderOptions& options);

}  // namespace sph::render
