#include "render/mesh_renderer.h"

#include <GL/gl.h>

#include <algorithm>

namespace sph::render {

void draw_surface(const surface::TriangleMesh& mesh, const io::Frame& frame, const Camera& camera,
                  const DrawOptions& options) {
  begin_picture(camera, options);
  if (mesh.triangles.empty()) return;
  const std::vector<Rgb> particle = particle_colours(frame, options.colour, nullptr, options.material_colours);
  const std::vector<float> normal = surface::vertex_normals(mesh);
  // Lambert lighting in eye space with the sprites' light (above left, toward the viewer),
  // worked out here so the drawing needs nothing past OpenGL 1.1.
  const Eigen::Matrix3d to_eye = camera.view().topLeftCorner<3, 3>();
  const Vec3 light = Vec3(-0.4, 0.6, 0.7).normalized();
  std::vector<float> colour(3 * mesh.vertex_count());
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const std::int64_t p = v < mesh.vertex_particle.size() ? mesh.vertex_particle[v] : -1;
    const Rgb base = p >= 0 && static_cast<std::size_t>(p) < particle.size() ? particle[p] : Rgb{0.8f, 0.8f, 0.8f};
    const Vec3 n = to_eye * Vec3(normal[3 * v], normal[3 * v + 1], normal[3 * v + 2]);
    const float shade = static_cast<float>(0.3 + 0.7 * std::max(n.dot(light), 0.0));
    for (int c = 0; c < 3; ++c) colour[3 * v + c] = base[c] * shade;
  }
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, mesh.vertices.data());
  glColorPointer(3, GL_FLOAT, 0, colour.data());
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(mesh.triangles.size()), GL_UNSIGNED_INT, mesh.triangles.data());
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
}

}  // namespace sph::render
