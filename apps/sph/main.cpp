// `sph`: the command line of DESIGN.md (run, validate, diff, --version).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "runner/run.h"
#include "runner/version.h"

int main(int argc, char** argv) {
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
  if (*run_cmd) {
    if (steps_opt->count()) run.steps = steps;
    if (duration_opt->count()) run.duration = duration;
    if (seed_opt->count()) sets.push_back("solver.seed=" + std::to_string(seed));
    run.progress = !quiet;
    return sph::run_command(scene, sets, run);
  }
  if (*validate_cmd) return sph::validate_command(scene, sets, max_particles);
  if (*diff_cmd) return sph::diff_command(run_a, run_b, tol);
  std::cout << app.help() << "\n";
  return sph::kExitBadInput;
}
