#include "render/render_run.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "common/frame_io.h"
#include "common/schema.h"
#include "render/mesh_renderer.h"
#include "render/offscreen.h"
#include "render/particle_renderer.h"
#include "render/png_io.h"
#include "surface/particle_surface.h"
#include "surface/run_info.h"

namespace sph::render {

namespace fs = std::filesystem;

namespace {

// The particles' bounding box, grown by a particle radius.
std::pair<Vec3, Vec3> bounds(const io::Frame& f, double radius) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Vec3 p(f.points[3 * i], f.points[3 * i + 1], f.points[3 * i + 2]);
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  if (!(lo.x() <= hi.x())) lo = Vec3::Zero(), hi = Vec3::Ones();
  return {lo - Vec3::Constant(radius), hi + Vec3::Constant(radius)};
}

std::optional<Vec3> vec3_at(const nlohmann::json& block, const char* key) {
  if (!block.contains(key)) return std::nullopt;
  return json_to_vec3(block.at(key));
}

// The command line's settings over the scene's output.render block.
struct Settings {
  ColourMode colour = ColourMode::Material;
  int width = 960, height = 540;
  std::optional<Vec3> eye, target;
  bool box = true, surface = false;
};

Settings resolve(const RenderOptions& o, const nlohmann::json& scene_render) {
  Settings s;
  const nlohmann::json camera = scene_render.value("camera", nlohmann::json::object());
  s.colour = o.colour ? *o.colour : parse_colour_mode(scene_render.value("colour", std::string("material")));
  s.width = o.width.value_or(scene_render.value("width", s.width));
  s.height = o.height.value_or(scene_render.value("height", s.height));
  s.eye = o.eye ? o.eye : vec3_at(camera, "eye");
  s.target = o.target ? o.target : vec3_at(camera, "target");
  s.box = o.box.value_or(scene_render.value("box", true));
  s.surface = o.surface.value_or(scene_render.value("surface", false));
  return s;
}

}  // namespace

int render_command(const std::string& run_dir, const RenderOptions& options) {
  const fs::path dir(run_dir);
  if (!fs::exists(dir / "frames.pvd")) {
    std::fprintf(stderr, "sph render: %s is not a run folder (no frames.pvd)\n", run_dir.c_str());
    return 2;
  }
  surface::RunInfo info;
  Settings settings;
  surface::SurfaceOptions surface_options;
  try {
    info = surface::read_run_info(run_dir);
    settings = resolve(options, info.render);
    if (settings.surface) surface_options = surface::surface_options(info, options.surface_options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph render: %s\n", e.what());
    return 2;
  }
  try {
    // Spheres of half the finest body spacing look solid; the contact radius can be smaller.
    const double radius = std::max(info.particle_radius, 0.5 * info.spacing);
    const auto frames = io::read_pvd((dir / "frames.pvd").string());
    if (frames.empty()) throw std::runtime_error((dir / "frames.pvd").string() + ": lists no frames");
    OffscreenContext context(settings.width, settings.height);
    ParticleRenderer renderer;
    Camera camera;
    DrawOptions draw;
    draw.colour = settings.colour;
    draw.particle_radius = radius;
    draw.material_colours = material_palette(info.material_kinds);
    if (settings.box) draw.box = info.domain;
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const fs::path file = dir / frames[k].second;
      const io::Frame frame = io::read_frame(file.string());
      if (k == 0) {
        const auto [lo, hi] = bounds(frame, radius);
        camera = fit_camera(lo, hi, settings.width, settings.height);
        if (settings.target) camera.target = *settings.target;
        if (settings.eye) camera.eye = *settings.eye;
      }
      if (settings.surface) draw_surface(surface::surface_of_frame(frame, surface_options), frame, camera, draw);
      else renderer.draw(frame, camera, draw);
      fs::path png = file;
      png.replace_extension(".png");
      write_png(png.string(), settings.width, settings.height, context.pixels());
      if (options.progress) std::fprintf(stderr, "\rsph render: frame %zu of %zu", k + 1, frames.size());
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (options.progress) std::fprintf(stderr, "\n");
    std::printf("rendered %zu frames (%d x %d, %s, colour %s, %s) in %.2f s (%.1f ms per frame), beside the frames in %s\n",
                frames.size(), settings.width, settings.height, settings.surface ? "surface" : "particles",
                colour_mode_name(settings.colour).c_str(), context.renderer_name().c_str(), seconds,
                1000 * seconds / frames.size(), (dir / "frames").c_str());
    if (options.video && std::system("command -v ffmpeg > /dev/null 2>&1") == 0) {
      // 30 frames per second of video; the frame files are numbered by step, so glob them.
      // Even dimensions, as yuv420p needs; written under a temporary name, then renamed.
      const fs::path video = dir / "run.mp4", partial = dir / "run.partial.mp4";
      const std::string cmd = "ffmpeg -loglevel error -y -framerate 30 -pattern_type glob -i '" +
                              (dir / "frames").string() + "/frame_*.png' -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' " +
                              "-pix_fmt yuv420p '" + partial.string() + "'";
      if (std::system(cmd.c_str()) == 0) {
        fs::rename(partial, video);
        std::printf("video: %s\n", video.c_str());
      } else {
        fs::remove(partial);
        std::fprintf(stderr, "sph render: ffmpeg failed; the PNG frames are complete\n");
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph render: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace sph::render
