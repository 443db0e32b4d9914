#include "surface/surface_run.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "common/frame_io.h"

namespace sph::surface {

namespace fs = std::filesystem;

SurfaceOptions surface_options(const RunInfo& info, const SurfaceOverrides& overrides) {
  SurfaceOptions o;
  if (!(info.spacing > 0))
    throw InputError("scene.json", "no body gives a spacing, so the surface's scale is unknown");
  o.spacing = info.spacing;
  const nlohmann::json& s = info.surface;
  o.voxel = overrides.voxel.value_or(s.value("voxel", o.voxel));
  o.sphere_radius = overrides.sphere_radius.value_or(s.value("sphere_radius", o.sphere_radius));
  o.smoothing = overrides.smoothing.value_or(s.value("smoothing", o.smoothing));
  o.adaptivity = overrides.adaptivity.value_or(s.value("adaptivity", o.adaptivity));
  check(o);
  return o;
}

std::string surface_format(const RunInfo& info, const SurfaceOverrides& overrides) {
  const std::string format = overrides.format.value_or(info.surface.value("format", std::string("obj")));
  if (format != "obj" && format != "ply") throw std::invalid_argument("surface: format must be obj or ply, not " + format);
  return format;
}

std::string surface_path_for(const std::string& run_dir, const std::string& frame_file, const std::string& format) {
  std::string stem = fs::path(frame_file).stem().string();
  if (stem.rfind("frame_", 0) == 0) stem = "surface_" + stem.substr(6);
  return (fs::path(run_dir) / "surfaces" / (stem + "." + format)).string();
}

int surface_command(const std::string& run_dir, const SurfaceOverrides& overrides, bool progress) {
  const fs::path dir(run_dir);
  if (!fs::exists(dir / "frames.pvd")) {
    std::fprintf(stderr, "sph surface: %s is not a run folder (no frames.pvd)\n", run_dir.c_str());
    return 2;
  }
  SurfaceOptions options;
  std::string format;
  try {
    const RunInfo info = read_run_info(run_dir);
    options = surface_options(info, overrides);
    format = surface_format(info, overrides);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph surface: %s\n", e.what());
    return 2;
  }
  try {
    const auto frames = io::read_pvd((dir / "frames.pvd").string());
    if (frames.empty()) throw std::runtime_error((dir / "frames.pvd").string() + ": lists no frames");
    fs::create_directories(dir / "surfaces");
    const auto start = std::chrono::steady_clock::now();
    SurfaceStats last;
    std::size_t triangles = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const io::Frame frame = io::read_frame((dir / frames[k].second).string());
      const TriangleMesh mesh = surface_of_frame(frame, options, &last);
      write_mesh(surface_path_for(run_dir, frames[k].second, format), mesh);
      triangles = mesh.triangle_count();
      if (progress) std::fprintf(stderr, "\rsph surface: frame %zu of %zu", k + 1, frames.size());
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) std::fprintf(stderr, "\n");
    std::printf("surfaced %zu frames in %.2f s (%.1f ms per frame; voxel %.3g spacings); last frame: %zu %s, %zu "
                "triangles, %s; in %s\n",
                frames.size(), seconds, 1000 * seconds / frames.size(), options.voxel, last.components,
                last.components == 1 ? "surface" : "surfaces", triangles, last.closed ? "closed" : "NOT closed",
                (dir / "surfaces").c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph surface: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace sph::surface
