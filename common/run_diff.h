// The engine of `sph diff RUN_A RUN_B [--tol T]`: compares two run folders frame by frame.
//
// A run folder holds frames/frame_000000.vtp ... (and/or .ply) and frames.pvd. Frames with
// the same file name are compared; particles are matched by their "id" array (by index
// when neither frame has one). Compared: the frame time, the points and every other array
// both frames have ("id" itself only defines the matching). An array present in one frame
// only is not a difference.
//
// Value rule (the same for every compared number): bit-identical values are equal; else a
// NaN on either side is a difference (deviation +inf); else with tol == 0 any bit
// difference counts (so +0 vs -0 differs, with deviation 0); else |a - b| <= tol is equal.
// Integers: equal when a == b or |a - b| <= tol.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "common/frame_io.h"
#include "common/types.h"

namespace sph::io {

struct FrameDeviation {
  std::string file;             // frame file name, e.g. "frame_000010.vtp"
  double max_deviation = 0;     // largest |a - b| over all compared values (+inf: NaN vs number)
  std::string array;            // where it is: "points", "velocity", ...; "" when nothing differs
  ParticleId worst_id = -1;     // the particle it belongs to; -1 when nothing differs
  bool equal = true;            // every value (and the time) within tol, same particle set
  std::size_t differing = 0;    // number of values beyond tol
};

struct DiffResult {
  bool equal = true;                  // within tol everywhere, same frame set, same particle sets
  std::vector<std::string> problems;  // structural differences, one readable line each
  std::vector<FrameDeviation> frames; // one per frame file both runs have, in file-name order
};

// Throws sph::InputError if a run folder or its frames/ folder is missing, or a frame file
// cannot be read.
DiffResult diff_runs(const std::string& run_a, const std::string& run_b, double tol);

// Compares two frames under the rules above; structural problems are appended to `problems`
// prefixed with `file`.
FrameDeviation diff_frames(const std::string& file, const Frame& a, const Frame& b, double tol,
                           std::vector<std::string>& problems);

// The report `sph diff` prints: one line per frame with its largest deviation, then the
// problems, then "equal" or "different".
void print_diff(std::ostream& out, const DiffResult& r, double tol);

}  // namespace sph::io
