// `sph run`: build a system from a scene, step it, and write the run folder of DESIGN.md
// (summary.json, stats.csv, scene.json, frames/, frames.pvd).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "common/frame_io.h"
#include "runner/build.h"

namespace sph {

// The frame a run writes of the system's present state (scene units; every per-particle array
// of the particles and the extensions): what the frames hold and what the viewer draws.
io::Frame make_frame(const System& system);

// Exit codes of the command-line contract.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitBadInput = 2, kExitUnstable = 3, kExitDifferent = 4 };

struct RunOptions {
  std::string out_dir;                 // "" -> out/<scene name>
  std::optional<long> steps;           // overrides the scene's steps / duration
  std::optional<double> duration;
  int threads = 0;                     // 0: OpenMP default
  std::string format;                  // "" -> scene's output.format
  int every = 0;                       // 0 -> scene's output.every
  bool force = false;                  // clear a non-empty output folder
  bool progress = true;
  std::uint64_t max_particles = 0;
  bool continue_when_unstable = false;  // --on-unstable continue: keep going, still exit 3
  long checkpoint_every = 0;           // --checkpoint-every N: DIR/checkpoint.bin every N steps (0: none)
};

// How run_system steps and writes (resolved from the options and the scene).
struct RunControl {
  long end_step = 0;     // the run stops after this step
  double end_time = 0;   // > 0 (an adaptive step and a duration): the run stops at this time
  int every = 1;         // steps between stats rows and frames
  std::string format = "vtp";
  bool progress = true;
  bool continue_when_unstable = false;
  long checkpoint_every = 0;  // 0: no checkpoints
};
template <class Archive>
void state_fields(Archive& a, RunControl& c) {
  a(c.end_step), a(c.end_time), a(c.every), a(c.format), a(c.progress), a(c.continue_when_unstable), a(c.checkpoint_every);
}

// Loads the scene (with --set overrides), validates, builds and runs it. Returns the exit
// code; messages go to standard error, the final one-line summary to standard output.
// `out_dir_used` (optional) receives the output folder (out/<scene name> by default).
int run_command(const std::string& scene_path, const std::vector<std::string>& sets, const RunOptions& options,
                std::string* out_dir_used = nullptr);

// Runs an already built system, writing outputs into out_dir (which must exist and be empty).
// The runtime guard (runner/guard.h) stops it at the first instability with exit 3, or with
// `continue_when_unstable` lets it run to the end and still returns 3. With
// checkpoint_every, the whole state goes to out_dir/checkpoint.bin (written, then renamed)
// after every that many steps and after the last one.
int run_system(System& system, const std::string& out_dir, const RunControl& control);

// `sph resume DIR [--steps N | --duration S]`: rebuilds the run's scene (DIR/scene.json),
// loads DIR/checkpoint.bin over it, removes the frames and the stats, tears and breaks rows
// written after the checkpoint, and steps on to step N (the total, as for `sph run`; default:
// the end the run was started with). The result has the same bits as a run never stopped.
struct ResumeOptions {
  std::optional<long> steps;  // the run's total number of steps
  std::optional<double> duration;
  int threads = 0;
  bool progress = true;
  std::optional<bool> continue_when_unstable;  // default: as the run was started
};
int resume_command(const std::string& run_dir, const ResumeOptions& options);

// `sph validate`: load, validate and build, run nothing.
int validate_command(const std::string& scene_path, const std::vector<std::string>& sets, std::uint64_t max_particles);

// `sph diff`.
int diff_command(const std::string& run_a, const std::string& run_b, double tol);

}  // namespace sph
