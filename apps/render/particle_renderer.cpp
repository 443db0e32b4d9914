#include "render/particle_renderer.h"

#include "render/line_shapes.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <cstdio>

namespace sph::render {

namespace {

// The sprite covers the sphere's silhouette: 2 r pixels_per_unit / depth across.
const char* kVertexShader = R"(#version 120
uniform float radius;
uniform float pixels_per_unit;
varying vec3 colour;
void main() {
  vec4 eye = gl_ModelViewMatrix * gl_Vertex;
  gl_Position = gl_ProjectionMatrix * eye;
  gl_PointSize = max(2.0 * radius * pixels_per_unit / max(-eye.z, 1e-6), 1.0);
  colour = gl_Color.rgb;
}
)";

// Inside the sprite's disc, the sphere's normal is (x, y, sqrt(1 - x^2 - y^2)); outside it,
// nothing. Lambert lighting from above left, plus ambient.
const char* kFragmentShader = R"(#version 120
varying vec3 colour;
void main() {
  vec2 p = gl_PointCoord * 2.0 - 1.0;
  float r2 = dot(p, p);
  if (r2 > 1.0) discard;
  vec3 n = vec3(p.x, -p.y, sqrt(1.0 - r2));
  float diffuse = max(dot(n, normalize(vec3(-0.4, 0.6, 0.7))), 0.0);
  gl_FragColor = vec4(colour * (0.3 + 0.7 * diffuse), 1.0);
}
)";

unsigned compile(GLenum type, const char* source) {
  const GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &source, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {0};
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    std::fprintf(stderr, "render: shader did not compile (%s); drawing flat points\n", log);
    glDeleteShader(s);
    return 0;
  }
  return s;
}

}  // namespace

ParticleRenderer::ParticleRenderer() {
  const unsigned vs = compile(GL_VERTEX_SHADER, kVertexShader), fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
  if (vs && fs) {
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) {
      glDeleteProgram(program_);
      program_ = 0;
    } else {
      radius_location_ = glGetUniformLocation(program_, "radius");
      scale_location_ = glGetUniformLocation(program_, "pixels_per_unit");
    }
  }
  if (vs) glDeleteShader(vs);
  if (fs) glDeleteShader(fs);
}

ParticleRenderer::~ParticleRenderer() {
  if (program_) glDeleteProgram(program_);
}

void begin_picture(const Camera& camera, const DrawOptions& options) {
  glViewport(0, 0, camera.width, camera.height);
  glClearColor(options.background[0], options.background[1], options.background[2], 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glMatrixMode(GL_PROJECTION);
  const Eigen::Matrix4d projection = camera.projection(), view = camera.view();
  glLoadMatrixd(projection.data());  // Eigen is column-major, as OpenGL wants
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(view.data());

  if (options.box) {
    std::vector<float> edges;
    add_box_edges(edges, options.box->first, options.box->second);
    draw_line_segments(edges, {0.45f, 0.47f, 0.52f});
  }
}

void ParticleRenderer::draw(const io::Frame& frame, const Camera& camera, const DrawOptions& options) {
  begin_picture(camera, options);

  const std::vector<Rgb> colours = particle_colours(frame, options.colour, nullptr, options.material_colours);
  const std::size_t n = frame.size();
  points_.resize(3 * n);
  colours_.resize(3 * n);
  for (std::size_t i = 0; i < 3 * n; ++i) points_[i] = static_cast<float>(frame.points[i]);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) colours_[3 * i + c] = colours[i][c];
  if (program_) {
    glUseProgram(program_);
    glUniform1f(radius_location_, static_cast<float>(options.particle_radius));
    glUniform1f(scale_location_, static_cast<float>(camera.pixels_per_unit()));
    glEnable(GL_VERTEX_PROGRAM_POINT_SIZE);
    glEnable(GL_POINT_SPRITE);
  } else {
    glEnable(GL_POINT_SMOOTH);
    glPointSize(4);
  }
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_COLOR_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, points_.data());
  glColorPointer(3, GL_FLOAT, 0, colours_.data());
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(n));
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
  if (program_) {
    glDisable(GL_POINT_SPRITE);
    glDisable(GL_VERTEX_PROGRAM_POINT_SIZE);
    glUseProgram(0);
  }
}

void draw_line_segments(const std::vector<float>& ends, const Rgb& colour, float width) {
  if (ends.empty()) return;
  glLineWidth(width);
  glColor3f(colour[0], colour[1], colour[2]);
  glEnableClientState(GL_VERTEX_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, ends.data());
  glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(ends.size() / 3));
  glDisableClientState(GL_VERTEX_ARRAY);
  glLineWidth(1);
}

}  // namespace sph::render
