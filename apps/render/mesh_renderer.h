// Draws a particle surface (apps/surface) in place of the particles: each vertex takes the
// colour of the particle it lies nearest to, in the chosen colour mode, lit as the particle
// sprites are. Same camera, box and background as ParticleRenderer::draw.
#pragma once

#include "render/particle_renderer.h"
#include "surface/mesh.h"

namespace sph::render {

// Clears, draws the box (when asked) and the surface of `frame`.
void draw_surface(const surface::TriangleMesh& mesh, const io::Frame& frame, const Camera& camera,
                  const DrawOptions& options);

}  // namespace sph::render
