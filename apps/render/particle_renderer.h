// Draws a frame's particles as shaded spheres into the current OpenGL context (2.1 with
// GLSL 1.20: point sprites whose fragments are shaded as the sphere seen through them),
// plus an optional wireframe box. The same code serves the window and the offscreen path.
#pragma once

#include <optional>
#include <vector>

#include "common/frame_io.h"
#include "render/camera.h"
#include "render/colour_map.h"

namespace sph::render {

struct DrawOptions {
  ColourMode colour = ColourMode::Material;
  double particle_radius = 0.5;            // scene units
  std::optional<std::pair<Vec3, Vec3>> box;  // the domain, drawn as lines
  Rgb background{0.11f, 0.12f, 0.14f};
  std::vector<Rgb> material_colours;  // per material index (empty: a fixed palette)
};

// Clears the viewport (camera.width x camera.height), loads the camera's matrices and draws
// the box when asked: the start of every picture, of particles or of a surface.
void begin_picture(const Camera& camera, const DrawOptions& options);
// Line segments (xyz of both ends, scene units) in one colour, depth-tested.
void draw_line_segments(const std::vector<float>& ends, const Rgb& colour, float width = 1);

class ParticleRenderer {
 public:
  // Needs a current context; compiles the sphere shader (falls back to round flat points
  // where GLSL is missing).
  ParticleRenderer();
  ~ParticleRenderer();
  ParticleRenderer(const ParticleRenderer&) = delete;
  ParticleRenderer& operator=(const ParticleRenderer&) = delete;

  // Clears the viewport (camera.width x camera.height) and draws.
  void draw(const io::Frame& frame, const Camera& camera, const DrawOptions& options);
  bool shaded() const { return program_ != 0; }
  // Line segments (xyz of both ends, scene units) in one colour, depth-tested, over what
  // draw() left: fibres, fresh fracture disks. Uses draw()'s camera.
  void draw_lines(const std::vector<float>& ends, const Rgb& colour, float width = 1) {
    draw_line_segments(ends, colour, width);
  }

 private:
  unsigned program_ = 0;
  int radius_location_ = -1, scale_location_ = -1;
  std::vector<float> points_, colours_;  // reused between frames
};

}  // namespace sph::render
