// `sph-view SCENE`: the interactive viewer (freeglut, OpenGL). It runs the scene while you
// watch, orbit and zoom, grab particles on a spring and tear bodies by hand, or cut them with
// the scalpel; `--script FILE` plays timed input instead (view/script.h) for tests and demos.
#include <GL/freeglut.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <memory>

#include "render/png_io.h"
#include "runner/openmp_wait.h"
#include "view/script.h"
#include "view/viewer.h"

namespace {

std::unique_ptr<sph::view::Viewer> viewer;
std::vector<sph::view::ScriptEvent> script;
std::size_t next_event = 0;
long frame = 0;
int width = 960, height = 540;
double last_x = 0, last_y = 0;  // the script's last press or move
int button = -1;                // GLUT button held
std::chrono::steady_clock::time_point last_frame;
int exit_code = 0;

void draw_text(double x, double y, const std::string& text) {
  glRasterPos2d(x, y);
  glutBitmapString(GLUT_BITMAP_8_BY_13, reinterpret_cast<const unsigned char*>(text.c_str()));
}

void draw_overlay() {
  glDisable(GL_DEPTH_TEST);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0, width, height, 0, -1, 1);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  const auto lines = viewer->show_help() ? viewer->help() : viewer->overlay();
  if (viewer->show_help()) {
    glColor4f(0, 0, 0, 0.6f);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glRectd(10, 10, width - 10, 30 + 16.0 * lines.size());
    glDisable(GL_BLEND);
  }
  glColor3f(0.92f, 0.92f, 0.92f);
  for (std::size_t k = 0; k < lines.size(); ++k) draw_text(16, 26 + 16.0 * k, lines[k]);
  glEnable(GL_DEPTH_TEST);
}

void screenshot(const std::string& path) {
  std::vector<std::uint8_t> bottom_up(static_cast<std::size_t>(width) * height * 4), rgba(bottom_up.size());
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, bottom_up.data());
  const std::size_t row = static_cast<std::size_t>(width) * 4;
  for (int y = 0; y < height; ++y) std::copy_n(bottom_up.data() + (height - 1 - y) * row, row, rgba.data() + y * row);
  sph::render::write_png(path, width, height, rgba);
}

// The script's events due by this frame, in order: before the frame is stepped and drawn,
// all up to the first screenshot; after it is drawn, the screenshots.
void play_script(bool after_draw) {
  while (next_event < script.size() && script[next_event].frame <= frame) {
    const auto& e = script[next_event];
    if ((e.kind == "screenshot") != after_draw) return;
    ++next_event;
    if (e.kind == "key") viewer->key(e.text);
    else if (e.kind == "down") viewer->press(last_x = e.x, last_y = e.y);
    else if (e.kind == "press-on" || e.kind == "hover-on") {
      const auto at = viewer->screen_position(static_cast<sph::ParticleId>(e.x));
      if (!at) {
        std::fprintf(stderr, "sph-view: script line %d: particle %.0f is not on screen\n", e.line, e.x);
        exit_code = 1;
        glutLeaveMainLoop();
        return;
      }
      if (e.kind == "press-on") viewer->press(last_x = at->x(), last_y = at->y());
      else viewer->hover(last_x = at->x(), last_y = at->y());
    } else if (e.kind == "move") viewer->drag(last_x = e.x, last_y = e.y);
    else if (e.kind == "move-by") viewer->drag(last_x += e.x, last_y += e.y);
    else if (e.kind == "up") viewer->release();
    else if (e.kind == "report") std::ofstream(e.text) << viewer->report();
    else if (e.kind == "screenshot") screenshot(e.text);
    else if (e.kind == "quit") glutLeaveMainLoop();
  }
}

void display() {
  const auto now = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(now - last_frame).count();
  last_frame = now;
  if (!script.empty()) play_script(false);
  viewer->advance(wall);
  viewer->draw();
  draw_overlay();
  glFinish();
  if (!script.empty()) play_script(true);
  glutSwapBuffers();
  ++frame;
  if (viewer->quit_requested()) glutLeaveMainLoop();
  if (!script.empty() && next_event >= script.size()) glutLeaveMainLoop();
}

std::string key_name(unsigned char k) {
  if (k == ' ') return "space";
  if (k == 27) return "esc";
  return std::string(1, static_cast<char>(k));
}

}  // namespace

int main(int argc, char** argv) {
  // OpenMP threads that spin while idle would take the cores Mesa's rasteriser draws with. A
  // setenv here would come too late (libgomp reads it before main): this starts the viewer again
  // with it (openmp_wait.h). A user's own setting wins.
  sph::choose_openmp_wait(argv, "OMP_WAIT_POLICY", "passive");
  CLI::App app{"sph-view: watch a scene run, pull it and cut it"};
  std::string scene, script_file;
  std::vector<std::string> sets;
  int steps_per_frame = 0;
  app.add_option("scene", scene, "scene file (JSON)")->required();
  app.add_option("--set", sets, "override a scene value: dotted.path=JSON (repeatable)");
  app.add_option("--width", width, "window width")->check(CLI::Range(64, 8192));
  app.add_option("--height", height, "window height")->check(CLI::Range(64, 8192));
  app.add_option("--steps-per-frame", steps_per_frame, "fixed steps per frame instead of real time")
      ->check(CLI::PositiveNumber);
  app.add_option("--script", script_file, "play timed key and mouse events from FILE (fixed steps per frame)");
  try {
    app.parse(argc, argv);
    if (!script_file.empty()) script = sph::view::read_script(script_file);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph-view: %s\n", e.what());
    return 2;
  }

  glutInit(&argc, argv);
  glutInitDisplayMode(GLUT_RGBA | GLUT_DOUBLE | GLUT_DEPTH);
  glutInitWindowSize(width, height);
  glutCreateWindow(("sph-view: " + scene).c_str());
  glutSetOption(GLUT_ACTION_ON_WINDOW_CLOSE, GLUT_ACTION_GLUTMAINLOOP_RETURNS);
  try {
    viewer = std::make_unique<sph::view::Viewer>(scene, sets, width, height);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph-view: %s\n", e.what());
    return 2;
  }
  if (steps_per_frame > 0) viewer->set_fixed_steps(steps_per_frame);
  else if (!script.empty()) viewer->set_fixed_steps(1);
  std::printf("sph-view: OpenGL renderer %s\n", reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
  glutDisplayFunc(display);
  glutIdleFunc([] { glutPostRedisplay(); });
  glutReshapeFunc([](int w, int h) {
    width = w, height = h;
    viewer->resize(w, h);
  });
  glutKeyboardFunc([](unsigned char k, int, int) { viewer->key(key_name(k)); });
  glutMouseFunc([](int b, int state, int x, int y) {
    if (b == 3 || b == 4) {  // the wheel
      if (state == GLUT_DOWN) viewer->zoom(b == 3 ? 0.9 : 1.1);
      return;
    }
    if (state == GLUT_DOWN) {
      button = b;
      last_x = x, last_y = y;
      if (b == GLUT_LEFT_BUTTON) viewer->press(x, y);
    } else {
      if (b == GLUT_LEFT_BUTTON) viewer->release();
      button = -1;
    }
  });
  glutPassiveMotionFunc([](int x, int y) { viewer->hover(x, y); });
  glutMotionFunc([](int x, int y) {
    if (button == GLUT_LEFT_BUTTON) viewer->drag(x, y);
    if (button == GLUT_RIGHT_BUTTON) viewer->zoom(std::exp(0.01 * (y - last_y)));
    if (button == GLUT_MIDDLE_BUTTON) viewer->pan(x - last_x, y - last_y);
    last_x = x, last_y = y;
  });
  last_frame = std::chrono::steady_clock::now();
  glutMainLoop();
  viewer.reset();
  return exit_code;
}
