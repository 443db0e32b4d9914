// The offscreen renderer (apps/render): a known block of particles lands where the camera
// puts it, nothing is drawn elsewhere, colour modes change the pixels, and the PNG reads
// back at the size asked for.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "render/camera.h"
#include "render/colour_map.h"
#include "render/offscreen.h"
#include "render/png_io.h"
#include "render/particle_renderer.h"
#include "render/mesh_renderer.h"
#include "surface/particle_surface.h"

namespace sph::render {
namespace {

constexpr int kSize = 200;

// A 5 x 5 x 5 block centred on the origin, spacing 0.1, with speeds rising along x.
io::Frame block_frame() {
  io::Frame f;
  io::FrameArray velocity{"velocity", 3, false, {}, {}};
  io::FrameArray material{"material", 1, true, {}, {}};
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) {
        f.points.insert(f.points.end(), {0.1 * (i - 2), 0.1 * (j - 2), 0.1 * (k - 2)});
        velocity.reals.insert(velocity.reals.end(), {0.5 * i, 0, 0});
        material.ints.push_back(0);
      }
  f.arrays = {velocity, material};
  return f;
}

// Looking along +y at the origin from 3 units away.
Camera front_camera() {
  Camera c;
  c.eye = Vec3(0, -3, 0);
  c.target = Vec3::Zero();
  c.width = c.height = kSize;
  return c;
}

struct Pixel {
  int r, g, b;
  bool operator==(const Pixel&) const = default;
};
Pixel at(const std::vector<std::uint8_t>& rgba, int x, int y) {
  const std::size_t k = 4 * (static_cast<std::size_t>(y) * kSize + x);
  return {rgba[k], rgba[k + 1], rgba[k + 2]};
}

TEST(Render, TheBlockCoversWhereTheCameraProjectsItAndNothingElse) {
  OffscreenContext context(kSize, kSize);
  ParticleRenderer renderer;
  EXPECT_TRUE(renderer.shaded()) << context.renderer_name();
  DrawOptions options;
  options.particle_radius = 0.05;
  const Camera camera = front_camera();
  renderer.draw(block_frame(), camera, options);
  const std::vector<std::uint8_t> rgba = context.pixels();
  ASSERT_EQ(rgba.size(), 4u * kSize * kSize);
  const Pixel background{static_cast<int>(std::lround(options.background[0] * 255)),
                         static_cast<int>(std::lround(options.background[1] * 255)),
                         static_cast<int>(std::lround(options.background[2] * 255))};
  // The block's silhouette: its front face at depth 2.75 reaches 0.25 from the axis, so
  // r = 0.25 * pixels_per_unit / 2.75 pixels from the image centre (the back face projects
  // smaller).
  const double half = 0.25 * camera.pixels_per_unit() / 2.75;
  const double c = 0.5 * kSize;
  int inside = 0, inside_drawn = 0, outside = 0, outside_drawn = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double dx = std::abs(x + 0.5 - c), dy = std::abs(y + 0.5 - c);
      const bool drawn = !(at(rgba, x, y) == background);
      if (std::max(dx, dy) < half - 6) ++inside, inside_drawn += drawn;     // well inside the face
      if (std::max(dx, dy) > half + 2) ++outside, outside_drawn += drawn;   // clear of it
    }
  ASSERT_GT(inside, 500);
  // Touching spheres on a square lattice cover pi/4 of the front face by themselves; the
  // layers behind show through some of the gaps.
  EXPECT_GT(inside_drawn, 0.785 * inside);
  EXPECT_EQ(outside_drawn, 0) << "of " << outside;
}

TEST(Render, ColourModesChangeThePixels) {
  OffscreenContext context(kSize, kSize);
  ParticleRenderer renderer;
  DrawOptions options;
  options.particle_radius = 0.05;
  const io::Frame frame = block_frame();
  renderer.draw(frame, front_camera(), options);
  const auto by_material = context.pixels();
  options.colour = ColourMode::Speed;
  renderer.draw(frame, front_camera(), options);
  const auto by_speed = context.pixels();
  // Speed rises with x: the left of the block is dark on the ramp, the right bright.
  const int y = kSize / 2, left = kSize / 2 - 20, right = kSize / 2 + 20;
  EXPECT_FALSE(at(by_material, left, y) == at(by_speed, left, y));
  const Pixel l = at(by_speed, left, y), r = at(by_speed, right, y);
  EXPECT_GT(r.r + r.g + r.b, l.r + l.g + l.b + 60);
  // With no damage array, damage mode falls back to material colours exactly.
  options.colour = ColourMode::Damage;
  renderer.draw(frame, front_camera(), options);
  EXPECT_EQ(context.pixels(), by_material);
}

// The block's surface (apps/surface) drawn instead of its particles: a solid face, so every
// pixel well inside the silhouette is drawn (the spheres left gaps), nothing clear of it, and
// the vertices carry the particles' colours (speed rising along x).
TEST(Render, TheSurfaceFillsTheBlocksSilhouetteInItsParticlesColours) {
  OffscreenContext context(kSize, kSize);
  DrawOptions options;
  surface::SurfaceOptions surface_options;
  surface_options.spacing = 0.1;
  const io::Frame frame = block_frame();
  const surface::TriangleMesh mesh = surface::surface_of_frame(frame, surface_options);
  const Camera camera = front_camera();
  draw_surface(mesh, frame, camera, options);
  const auto rgba = context.pixels();
  const Pixel background{static_cast<int>(std::lround(options.background[0] * 255)),
                         static_cast<int>(std::lround(options.background[1] * 255)),
                         static_cast<int>(std::lround(options.background[2] * 255))};
  const double half = 0.25 * camera.pixels_per_unit() / 2.75, c = 0.5 * kSize;
  int inside = 0, inside_drawn = 0, outside = 0, outside_drawn = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const double dx = std::abs(x + 0.5 - c), dy = std::abs(y + 0.5 - c);
      const bool drawn = !(at(rgba, x, y) == background);
      if (std::max(dx, dy) < half - 6) ++inside, inside_drawn += drawn;
      if (std::max(dx, dy) > half + 4) ++outside, outside_drawn += drawn;
    }
  ASSERT_GT(inside, 500);
  EXPECT_EQ(inside_drawn, inside);
  EXPECT_EQ(outside_drawn, 0) << "of " << outside;
  options.colour = ColourMode::Speed;
  draw_surface(mesh, frame, camera, options);
  const auto by_speed = context.pixels();
  const int y = kSize / 2, left = kSize / 2 - 20, right = kSize / 2 + 20;
  const Pixel l = at(by_speed, left, y), r = at(by_speed, right, y);
  EXPECT_GT(r.r + r.g + r.b, l.r + l.g + l.b + 60);
}

TEST(Render, ThePngReadsBackAtItsSize) {
  OffscreenContext context(kSize, 120);
  ParticleRenderer renderer;
  Camera camera = front_camera();
  camera.height = 120;
  DrawOptions options;
  options.particle_radius = 0.05;
  renderer.draw(block_frame(), camera, options);
  const auto rgba = context.pixels();
  const std::string path = (std::filesystem::temp_directory_path() / "sph_render_test.png").string();
  write_png(path, kSize, 120, rgba);
  int w = 0, h = 0;
  EXPECT_EQ(read_png(path, &w, &h), rgba);
  EXPECT_EQ(w, kSize);
  EXPECT_EQ(h, 120);
  std::filesystem::remove(path);
}

TEST(Render, TheProjectorPutsTheTargetAtTheCentre) {
  const Camera c = front_camera();
  const auto at = c.projector()(c.target);
  ASSERT_TRUE(at);
  EXPECT_NEAR(at->x(), kSize / 2.0, 1e-9);
  EXPECT_NEAR(at->y(), kSize / 2.0, 1e-9);
  EXPECT_NEAR(at->z(), 3, 1e-12);  // eye depth
  // 0.1 to the right (+x seen along +y) and up (+z) at depth 3: pixels_per_unit * 0.1 / 3.
  const auto off = c.projector()(Vec3(0.1, 0, 0.1));
  EXPECT_NEAR(off->x() - kSize / 2.0, c.pixels_per_unit() * 0.1 / 3, 1e-9);
  EXPECT_NEAR(kSize / 2.0 - off->y(), c.pixels_per_unit() * 0.1 / 3, 1e-9);
  EXPECT_FALSE(c.projector()(Vec3(0, -4, 0)));  // behind the eye
}

TEST(Render, AFittedCameraSeesTheWholeBox) {
  const Vec3 lo(-1, 2, 0), hi(3, 5, 1.5);
  for (const auto& [w, h] : {std::pair{960, 540}, std::pair{300, 600}}) {
    const Camera c = fit_camera(lo, hi, w, h);
    const Eigen::Matrix4d m = c.projection() * c.view();
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(), (corner & 4) ? hi.z() : lo.z());
      const Eigen::Vector4d clip = m * Eigen::Vector4d(p.x(), p.y(), p.z(), 1);
      ASSERT_GT(clip.w(), 0);
      EXPECT_LT(std::abs(clip.x() / clip.w()), 1) << w << "x" << h << " corner " << corner;
      EXPECT_LT(std::abs(clip.y() / clip.w()), 1) << w << "x" << h << " corner " << corner;
    }
  }
}

TEST(Render, AnUnknownColourModeIsRefusedWithTheChoices) {
  EXPECT_EQ(parse_colour_mode("stress"), ColourMode::Stress);
  try {
    parse_colour_mode("spead");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("speed"), std::string::npos);
  }
}

// `sph run --render` on a small scene: one PNG beside each frame, at the size asked for.
TEST(RenderCommand, RunWithRenderWritesAPngPerFrame) {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / "sph_render_command_test";
  fs::remove_all(out);
  const std::string cmd = std::string(SPH_BINARY) + " run " + SPH_SOURCE_DIR +
                          "/scenes/elastic/jelly_drop.json --steps 40 --every 20 --quiet --render --no-video "
                          "--width 160 --height 90 --colour speed --out " + out.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  int frames = 0;
  for (const auto& e : fs::directory_iterator(out / "frames")) {
    if (e.path().extension() != ".png") continue;
    ++frames;
    int w = 0, h = 0;
    const auto rgba = read_png(e.path().string(), &w, &h);
    EXPECT_EQ(w, 160);
    EXPECT_EQ(h, 90);
  }
  EXPECT_EQ(frames, 3);  // steps 0, 20 and 40
  fs::remove_all(out);
}

// The scene's output.render block sets size and colour; a flag overrides it. With ffmpeg
// installed (scripts/debian-packages.txt) the run gets a video with one picture per frame.
TEST(RenderCommand, SceneSettingsFlagsAndVideo) {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / ("sph_render_scene_test_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string run = std::string(SPH_BINARY) + " run " + SPH_SOURCE_DIR +
                          "/scenes/elastic/jelly_drop.json --steps 40 --every 10 --quiet --out " + out.string() +
                          " --set output.render.width=120 --set output.render.height=64" +
                          " --set 'output.render.camera.eye=[0.5,-0.6,0.3]' > /dev/null";
  ASSERT_EQ(std::system(run.c_str()), 0) << run;
  const std::string render = std::string(SPH_BINARY) + " render " + out.string() + " --quiet > /dev/null";
  ASSERT_EQ(std::system(render.c_str()), 0) << render;
  int w = 0, h = 0;
  const auto scene_sized = read_png((out / "frames" / "frame_000004.png").string(), &w, &h);
  EXPECT_EQ(w, 120);
  EXPECT_EQ(h, 64);
  // Five pictures, 30 per second: the video lasts 5/30 s.
  const fs::path video = out / "run.mp4";
  ASSERT_TRUE(fs::exists(video));
  EXPECT_FALSE(fs::exists(out / "run.partial.mp4"));
  const std::string probe = "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,width "
                            "-of csv=p=0 '" + video.string() + "' > '" + (out / "probe.txt").string() + "'";
  ASSERT_EQ(std::system(probe.c_str()), 0);
  std::ifstream probe_out(out / "probe.txt");
  std::string line;
  std::getline(probe_out, line);
  EXPECT_EQ(line, "120,5");
  // --width wins over the scene; --surface draws surfaces, which differ from the particles.
  const std::string again = std::string(SPH_BINARY) + " render " + out.string() +
                            " --quiet --no-video --width 90 --surface > /dev/null";
  ASSERT_EQ(std::system(again.c_str()), 0) << again;
  const auto surface = read_png((out / "frames" / "frame_000004.png").string(), &w, &h);
  EXPECT_EQ(w, 90);
  EXPECT_EQ(h, 64);
  const std::string particles = std::string(SPH_BINARY) + " render " + out.string() +
                                " --quiet --no-video --width 90 > /dev/null";
  ASSERT_EQ(std::system(particles.c_str()), 0) << particles;
  EXPECT_NE(read_png((out / "frames" / "frame_000004.png").string(), &w, &h), surface);
  EXPECT_NE(scene_sized.size(), surface.size());
  fs::remove_all(out);
}

}  // namespace
}  // namespace sph::render
