// `sph`: the command line of DESIGN.md (run, resume, validate, diff, render, surface, bench, study,
// --version).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "charts/bench_charts.h"
#include "render/render_run.h"
#include "runner/bench.h"
#include "runner/openmp_wait.h"
#include "runner/run.h"
#include "runner/version.h"
#include "study/trade_study.h"

int main(int argc, char** argv) {
  // A short spin, then sleep: near the idle speed of libgomp's default without its collapse when
  // another parallel program shares the cores (openmp_wait.h). A user's own setting wins.
  sph::choose_openmp_wait(argv, "GOMP_SPINCOUNT", sph::kSphSpinCount);
  CLI::App app{"sph: SPH fluids and tearable soft bodies in one particle loop"};
  app.require_subcommand(0, 1);
  bool show_version = false;
  app.add_flag("--version", show_version, "print version, git commit, compiler and flags");

  sph::RunOptions run;
  std::string scene;
  std::vector<std::string> sets;
  long steps = -1;
  double duration = -1;
  long seed = -1;
  auto* run_cmd = app.add_subcommand("run", "run a scene and write its outputs");
  run_cmd->add_option("scene", scene, "scene file (JSON)")->required();
  run_cmd->add_option("--out", run.out_dir, "output folder (default out/<scene name>)");
  auto* steps_opt = run_cmd->add_option("--steps", steps, "number of steps (overrides the scene)")->check(CLI::NonNegativeNumber);
  auto* duration_opt = run_cmd->add_option("--duration", duration, "simulated seconds (overrides the scene)")
                           ->excludes(steps_opt)
                           ->check(CLI::NonNegativeNumber);
  run_cmd->add_option("--threads", run.threads, "OpenMP threads (default: all cores)")->check(CLI::PositiveNumber);
  run_cmd->add_option("--set", sets, "override a scene value: dotted.path=JSON (repeatable)");
  run_cmd->add_option("--format", run.format, "frame format: vtp, ply or both");
  run_cmd->add_option("--every", run.every, "steps between output frames")->check(CLI::PositiveNumber);
  auto* seed_opt = run_cmd->add_option("--seed", seed, "random seed (solver.seed)")->check(CLI::NonNegativeNumber);
  run_cmd->add_option("--max-particles", run.max_particles, "refuse scenes with more particles (default: from free memory)");
  run_cmd->add_flag("--force", run.force, "clear a non-empty output folder");
  bool quiet = false;
  run_cmd->add_flag("--quiet", quiet, "no progress bar");
  std::string on_unstable = "stop";
  run_cmd->add_option("--on-unstable", on_unstable, "stop (default) or continue past the first instability (exit 3 either way)")
      ->check(CLI::IsMember({"stop", "continue"}));
  run_cmd->add_option("--checkpoint-every", run.checkpoint_every,
                      "write the whole state to DIR/checkpoint.bin every N steps and at the end (see `sph resume`)")
      ->check(CLI::PositiveNumber);
  bool render_after = false, surface_after = false;
  run_cmd->add_flag("--render", render_after, "also draw every frame as a PNG beside it (as `sph render`)");
  run_cmd->add_flag("--surface", surface_after,
                    "also write every frame's surface (as `sph surface`); with --render, draw the surfaces");

  // Rendering options, shared by `sph render` and `sph run --render`.
  // Rendering options, shared by `sph render` and `sph run --render`; what is not given comes
  // from the scene's output.render block.
  sph::render::RenderOptions render;
  std::string colour;
  std::vector<double> eye, target;
  int width = 0, height = 0;
  bool no_box = false, no_video = false, draw_surface = false;
  auto add_render_options = [&](CLI::App* cmd) {
    cmd->add_flag("--no-box", no_box, "do not draw the domain's box");
    cmd->add_flag("--no-video", no_video, "do not make run.mp4 even when ffmpeg is installed");
    cmd->add_option("--colour", colour, "colour by: material, speed, pressure, stress, damage, piece");
    cmd->add_option("--width", width, "image width in pixels (default 960)")->check(CLI::Range(1, 16384));
    cmd->add_option("--height", height, "image height in pixels (default 540)")->check(CLI::Range(1, 16384));
    cmd->add_option("--eye", eye, "camera position x y z (scene units; default: fitted)")->expected(3);
    cmd->add_option("--target", target, "point the camera looks at, x y z (default: the particles' centre)")->expected(3);
  };
  // Surface options, shared by `sph surface`, `sph run --surface` and `sph render --surface`;
  // what is not given comes from the scene's output.surface block.
  sph::surface::SurfaceOverrides surface;
  auto add_surface_options = [&](CLI::App* cmd) {
    cmd->add_option("--voxel", surface.voxel, "voxel size in particle spacings (default 1/3)");
    cmd->add_option("--sphere-radius", surface.sphere_radius, "radius of each particle's sphere in spacings (default 1)");
    cmd->add_option("--smoothing", surface.smoothing, "Gaussian smoothing passes over the level set (default 1)");
    cmd->add_option("--adaptivity", surface.adaptivity, "mesh adaptivity, 0 (uniform) to 1 (fewest polygons)");
  };
  add_render_options(run_cmd);
  add_surface_options(run_cmd);
  run_cmd->add_option("--surface-format", surface.format, "surface files: obj or ply (default obj)");
  std::string render_dir;
  auto* render_cmd = app.add_subcommand("render", "draw every frame of a finished run as a PNG beside it");
  render_cmd->add_option("run_dir", render_dir, "run folder (with frames.pvd)")->required();
  add_render_options(render_cmd);
  render_cmd->add_flag("--surface", draw_surface, "draw each frame's surface instead of its particles");
  add_surface_options(render_cmd);
  render_cmd->add_flag("--quiet", quiet, "no progress line");

  std::string surface_dir;
  auto* surface_cmd = app.add_subcommand("surface", "write the surface of every frame of a finished run (OBJ or PLY)");
  surface_cmd->add_option("run_dir", surface_dir, "run folder (with frames.pvd)")->required();
  add_surface_options(surface_cmd);
  surface_cmd->add_option("--format", surface.format, "obj or ply (default obj)");
  surface_cmd->add_flag("--quiet", quiet, "no progress line");

  sph::ResumeOptions resume;
  std::string resume_dir;
  long resume_steps = -1;
  double resume_duration = -1;
  auto* resume_cmd = app.add_subcommand("resume", "continue a run from its last checkpoint (--checkpoint-every)");
  resume_cmd->add_option("run_dir", resume_dir, "run folder (with checkpoint.bin)")->required();
  auto* resume_steps_opt =
      resume_cmd->add_option("--steps", resume_steps, "the run's total steps (default: as it was started)")
          ->check(CLI::NonNegativeNumber);
  auto* resume_duration_opt = resume_cmd->add_option("--duration", resume_duration, "the run's total simulated seconds")
                                  ->excludes(resume_steps_opt)
                                  ->check(CLI::NonNegativeNumber);
  resume_cmd->add_option("--threads", resume.threads, "OpenMP threads (default: all cores)")->check(CLI::PositiveNumber);
  std::string resume_on_unstable;
  resume_cmd->add_option("--on-unstable", resume_on_unstable, "stop or continue (default: as the run was started)")
      ->check(CLI::IsMember({"stop", "continue"}));
  resume_cmd->add_flag("--quiet", quiet, "no progress bar");

  auto* validate_cmd = app.add_subcommand("validate", "check a scene, run nothing");
  validate_cmd->add_option("scene", scene, "scene file (JSON)")->required();
  validate_cmd->add_option("--set", sets, "override a scene value: dotted.path=JSON (repeatable)");
  std::uint64_t max_particles = 0;
  validate_cmd->add_option("--max-particles", max_particles, "refuse scenes with more particles");

  std::string run_a, run_b;
  double tol = 0;
  auto* diff_cmd = app.add_subcommand("diff", "compare the frames of two runs particle by particle");
  diff_cmd->add_option("run_a", run_a, "first run folder")->required();
  diff_cmd->add_option("run_b", run_b, "second run folder")->required();
  diff_cmd->add_option("--tol", tol, "absolute tolerance in scene units (default 0: bitwise)")->check(CLI::NonNegativeNumber);

  sph::BenchOptions bench;
  long bench_steps = 0;
  auto* bench_cmd = app.add_subcommand("bench", "time the fixed benchmark cases (docs/performance.md)");
  bench_cmd->add_option("--json", bench.json_path, "also write the results to this JSON file");
  bench_cmd->add_option("--cases", bench.cases, "run the cases whose names match this regular expression (see --list)");
  bench_cmd->add_option("--threads", bench.threads, "comma-separated thread counts (default 1,2)");
  auto* bench_steps_opt = bench_cmd->add_option("--steps", bench_steps, "timed steps of every case (default: each case's own)")
                              ->check(CLI::Range(1L, 100000000L));
  bench_cmd->add_flag("--quick", bench.quick, "few steps; without --cases, a light subset (for tests)");
  bench_cmd->add_flag("--list", bench.list, "list the cases and run nothing");
  bench_cmd->add_flag("--memory", bench.memory, "also print where the bytes per particle go, array by array");
  bench_cmd->add_option("--root", bench.root, "source tree with the cases' scenes (default: the one sph was built from)");
  std::string bench_plot, bench_from;
  bench_cmd->add_option("--plot", bench_plot, "also draw the results into this folder: phases.png, memory.png, scaling.png");
  bench_cmd->add_option("--compare", bench.compare_path,
                        "compare the results with an earlier run's --json file, case by case (medians, spreads)");
  auto* bench_from_opt = bench_cmd->add_option(
      "--from", bench_from, "use an earlier run's --json file instead of running (with --plot, --compare or both)");
  for (const char* measuring : {"--json", "--cases", "--threads", "--steps", "--quick", "--list", "--memory", "--root"})
    bench_from_opt->excludes(measuring);

  sph::study::StudyOptions study;
  auto* study_cmd = app.add_subcommand("study", "the speed/accuracy trade study (docs/speed-accuracy.md)");
  study_cmd->add_flag("--small", study.small, "the small configuration the test suite runs (5 points, about 15 s)");
  study_cmd->add_option("--out", study.out_dir, "output folder (default out/study)");
  study_cmd->add_option("--only", study.only, "run only the points whose 'experiment knob setting' matches this regex");
  study_cmd->add_option("--threads", study.threads, "OpenMP threads (default: all cores)")->check(CLI::PositiveNumber);
  study_cmd->add_flag("--quiet", quiet, "no progress lines");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : sph::kExitBadInput;
  }
  if (show_version) {
    std::printf("%s\n", sph::version_text().c_str());
    return 0;
  }
  auto render_options = [&]() -> bool {
    try {
      if (!colour.empty()) render.colour = sph::render::parse_colour_mode(colour);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sph: --colour: %s\n", e.what());
      return false;
    }
    if (eye.size() == 3) render.eye = sph::Vec3(eye[0], eye[1], eye[2]);
    if (target.size() == 3) render.target = sph::Vec3(target[0], target[1], target[2]);
    if (width > 0) render.width = width;
    if (height > 0) render.height = height;
    if (no_box) render.box = false;
    if (draw_surface) render.surface = true;
    render.surface_options = surface;
    render.video = !no_video;
    render.progress = !quiet;
    return true;
  };
  if (*render_cmd) return render_options() ? sph::render::render_command(render_dir, render) : sph::kExitBadInput;
  if (*surface_cmd) return sph::surface::surface_command(surface_dir, surface, !quiet);
  if (*run_cmd) {
    if (steps_opt->count()) run.steps = steps;
    if (duration_opt->count()) run.duration = duration;
    if (seed_opt->count()) sets.push_back("solver.seed=" + std::to_string(seed));
    run.progress = !quiet;
    run.continue_when_unstable = on_unstable == "continue";
    if (render_after && !render_options()) return sph::kExitBadInput;
    std::string out_dir;
    const int code = sph::run_command(scene, sets, run, &out_dir);
    if (code != sph::kExitOk) return code;
    if (surface_after) {
      const int surfaced = sph::surface::surface_command(out_dir, surface, !quiet);
      if (surfaced != sph::kExitOk) return surfaced;
      render.surface = true;
    }
    return render_after ? sph::render::render_command(out_dir, render) : code;
  }
  if (*resume_cmd) {
    if (resume_steps_opt->count()) resume.steps = resume_steps;
    if (resume_duration_opt->count()) resume.duration = resume_duration;
    if (!resume_on_unstable.empty()) resume.continue_when_unstable = resume_on_unstable == "continue";
    resume.progress = !quiet;
    return sph::resume_command(resume_dir, resume);
  }
  if (*bench_cmd) {
    if (bench_steps_opt->count()) bench.steps = bench_steps;
    for (int a = 0; a < argc; ++a) bench.command_line += (a ? " " : "") + std::string(argv[a]);
    if (bench_from_opt->count() && bench_plot.empty() && bench.compare_path.empty()) {
      std::fprintf(stderr, "sph bench: --from needs --plot DIR (the folder to draw into) or --compare FILE\n");
      return sph::kExitBadInput;
    }
    if (bench_from_opt->count() && bench_plot.empty()) return sph::compare_command(bench.compare_path, bench_from);
    if (bench_plot.empty() || bench.list) return sph::bench_command(bench);
    if (const int code = sph::charts::prepare_chart_folder(bench_plot); code != 0) return code;
    if (bench_from_opt->count()) {
      if (!bench.compare_path.empty())
        if (const int code = sph::compare_command(bench.compare_path, bench_from); code != 0) return code;
      return sph::charts::draw_charts_from_file(bench_from, bench_plot);
    }
    nlohmann::json document;
    const int code = sph::bench_command(bench, &document);
    if (code != sph::kExitOk) return code;
    return sph::charts::draw_charts(document, bench_plot);
  }
  if (*validate_cmd) return sph::validate_command(scene, sets, max_particles);
  if (*diff_cmd) return sph::diff_command(run_a, run_b, tol);
  if (*study_cmd) {
    study.progress = !quiet;
    return sph::study::study_command(study);
  }
  std::cout << app.help() << "\n";
  return sph::kExitBadInput;
}
