#include "runner/run.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <csignal>
#include <cstdlib>
#include <optional>

#include "common/frame_io.h"
#include "common/run_diff.h"
#include "common/scene_parse.h"
#include "common/state_io.h"
#include "fluids/statistics.h"
#include "fracture/tearing.h"
#include "runner/guard.h"
#include "runner/progress.h"
#include "runner/version.h"

namespace fs = std::filesystem;

namespace sph {

namespace {

void write_text_atomically(const fs::path& path, const std::string& text) {
  io::write_file_atomically(path.string(), text);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot be read");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Prints `sph: WHAT` on standard error and returns the exit code of the command-line
// contract: 2 for bad input (a scene, a file, an option, a checkpoint), 1 for anything else.
int report_error(const std::exception& e) {
  std::cerr << "sph: " << e.what() << "\n";
  const bool bad_input = dynamic_cast<const InputError*>(&e) || dynamic_cast<const StateError*>(&e);
  return bad_input ? kExitBadInput : kExitFailure;
}

// FNV-1a over the bytes of the final state (ids, positions, velocities): a fingerprint for
// golden records.
std::uint64_t state_hash(const ParticleSet& p) {
  std::uint64_t hsh = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) hsh = (hsh ^ b[k]) * 1099511628211ull;
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    mix(&p.id[i], sizeof(ParticleId));
    mix(p.position[i].data(), 3 * sizeof(Real));
    mix(p.velocity_eval[i].data(), 3 * sizeof(Real));
  }
  return hsh;
}


// Where a run ends: after a number of steps, or, with the adaptive step and a duration,
// at that time (the steps it takes are not known in advance).
struct RunEnd {
  long steps = 0;
  double time = 0;  // > 0: stop at this time
};
RunEnd resolve_end(const Scene& scene, std::optional<long> steps, std::optional<double> duration) {
  if (!steps && !duration) steps = scene.solver.steps, duration = scene.solver.duration;
  if (steps) return {*steps, 0.0};
  if (scene.solver.adaptive_dt) return {std::numeric_limits<long>::max(), *duration};
  return {static_cast<long>(std::ceil(*duration / scene.solver.dt - 1e-9)), 0.0};
}

// Prepares the output folder: created if absent, used if empty, refused if not unless force.
void prepare_out_dir(const fs::path& dir, bool force) {
  if (fs::exists(dir)) {
    if (!fs::is_directory(dir)) throw InputError(dir.string(), "exists and is not a folder");
    if (!fs::is_empty(dir)) {
      if (!force) throw InputError(dir.string(), "output folder is not empty (use --force to clear it)");
      for (const auto& entry : fs::directory_iterator(dir)) fs::remove_all(entry.path());
    }
  } else {
    fs::create_directories(dir);
  }
}

}  // namespace

io::Frame make_frame(const System& s) {
  const ParticleSet& p = s.particles();
  const std::size_t n = p.size();
  const Real to_scene = 1 / s.sim_scale();
  io::Frame f;
  f.time = s.time();
  f.points.resize(3 * n);
  auto vec_array = [&](const std::string& name, const std::vector<Vec3>& v, Real factor) {
    io::FrameArray a{name, 3, false, std::vector<double>(3 * n), {}};
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) a.reals[3 * i + k] = v[i][k] * factor;
    f.arrays.push_back(std::move(a));
  };
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) f.points[3 * i + k] = p.position[i][k];
  // Lengths in scene units (DESIGN.md): velocity in scene units per second.
  vec_array("velocity", p.velocity_eval, to_scene);
  f.arrays.push_back({"density", 1, false, p.density, {}});
  f.arrays.push_back({"pressure", 1, false, p.pressure, {}});
  f.arrays.push_back({"mass", 1, false, p.mass, {}});
  io::FrameArray mat{"material", 1, true, {}, std::vector<std::int64_t>(p.material.begin(), p.material.end())};
  f.arrays.push_back(std::move(mat));
  // Neighbours within h (wall images not counted): tells full kernel support from a surface.
  // All 0 in a scene where no pass reads neighbour lists (System::neighbours() is empty).
  io::FrameArray nbrs{"neighbours", 1, true, {}, std::vector<std::int64_t>(n, 0)};
  if (s.neighbours().offset.size() == n + 1)
    for (std::size_t i = 0; i < n; ++i) nbrs.ints[i] = s.neighbours().count(static_cast<Index>(i));
  f.arrays.push_back(std::move(nbrs));
  io::FrameArray ids{"id", 1, true, {}, std::vector<std::int64_t>(p.id.begin(), p.id.end())};
  f.arrays.push_back(std::move(ids));
  for (const auto& [name, values] : p.attributes) f.arrays.push_back({name, 1, false, values, {}});
  std::vector<ExtensionArray> extra;
  for (const auto& e : s.extensions()) e->add_frame_arrays(s, extra);
  for (auto& a : extra) f.arrays.push_back({a.name, a.components, false, std::move(a.values), {}});
  return f;
}

namespace {

// 2: the adaptive step; 3: elastic lists end per slot; 4: elastic slot records; 5: the hash's
// positions in a scene without neighbour lists; 6: elastic pairs without W (derived); 7: no
// elastic strain (evaluated on demand); 8: no separate elastic reference positions; 9:
// elastic force terms unpadded
constexpr std::uint32_t kCheckpointVersion = 9;
constexpr const char* kCheckpointFile = "checkpoint.bin";

// What run_system keeps between steps besides the system: its outputs so far and its
// settings, saved in every checkpoint so that a resumed run writes on where it stopped.
struct RunnerState {
  RunControl control;
  int frame_index = 0;
  std::vector<std::pair<double, std::string>> pvd_entries;
  // Bytes of stats.csv, tears.csv and breaks.csv at the checkpoint; rows past them belong
  // to steps after it.
  std::uint64_t stats_bytes = 0, tears_bytes = 0, breaks_bytes = 0, breaks_written = 0;
  std::string status = "ok", diagnostic;
  std::vector<double> step_ms;
  double ms_since_row = 0, guard_ms = 0, wall_s = 0;
  long steps_since_row = 0;
  long checkpoints = 0;       // written so far, the one being written included
  double checkpoint_ms = 0;   // spent writing them
  std::vector<ParticleId> probe_id;
  bool has_guard = false;
  std::string version;  // build_info() of the binary that wrote the checkpoint
  // The steps taken: the first, the smallest and the largest, and how many steps each
  // criterion held the adaptive step below the scene's dt.
  double dt_first = 0, dt_min = 0, dt_max = 0;
  std::map<std::string, long> dt_limited_by;
};
template <class Archive>
void state_fields(Archive& a, RunnerState& r) {
  a(r.control), a(r.frame_index), a(r.pvd_entries), a(r.stats_bytes), a(r.tears_bytes), a(r.breaks_bytes);
  a(r.breaks_written), a(r.status), a(r.diagnostic), a(r.step_ms), a(r.ms_since_row), a(r.guard_ms), a(r.wall_s);
  a(r.steps_since_row), a(r.checkpoints), a(r.checkpoint_ms), a(r.probe_id), a(r.has_guard), a(r.version);
  a(r.dt_first), a(r.dt_min), a(r.dt_max), a(r.dt_limited_by);
}

// Whether a run that stops at a time has reached it (to rounding of the summed steps).
bool reached(const System& system, double end_time) {
  return end_time > 0 && system.time() >= end_time - 1e-9 * system.scene().solver.dt;
}

// A test hook: SPH_TEST_KILL_AFTER_STEP=N makes the process SIGKILL itself once step N and
// its outputs are written, as a crash would (tests/apps/test_checkpoint.cpp).
long kill_after_step() {
  const char* v = std::getenv("SPH_TEST_KILL_AFTER_STEP");
  return v ? std::atol(v) : -1;
}

// The run, fresh or `resumed` from a checkpoint (then the system, `r` and the guard come
// from it, and the outputs have been cut back to it).
int run_loop(System& system, const fs::path& dir, RunnerState r, const std::optional<RunGuard>& resumed_guard,
             bool resumed) {
  const RunControl& control = r.control;
  const Scene& scene = system.scene();
  const bool progress = control.progress, continue_when_unstable = control.continue_when_unstable;
  const int every = control.every;
  fs::create_directories(dir / "frames");
  if (!resumed) {
    write_text_atomically(dir / "scene.json", scene.resolved.dump(2) + "\n");
    // Probes follow the particle nearest their point at the start.
    for (const auto& probe : scene.probes) {
      const ParticleSet& p = system.particles();
      ParticleId best = -1;
      Real best_d = std::numeric_limits<Real>::infinity();
      for (std::size_t i = 0; i < p.size(); ++i) {
        const Real d = (p.position[i] - probe.point).squaredNorm();
        if (d < best_d) best_d = d, best = p.id[i];
      }
      r.probe_id.push_back(best);
    }
  }

  const bool write_vtp = control.format == "vtp" || control.format == "both";
  const bool write_ply = control.format == "ply" || control.format == "both";
  const auto mode = resumed ? std::ios::app : std::ios::trunc;
  std::ofstream stats(dir / "stats.csv", std::ios::out | mode);
  if (!resumed) {
    stats << "step,time,dt,particles,kinetic_energy,elastic_energy,max_speed,broken_pairs,disks,pieces,emitted,drained,"
             "ms_step,potential_energy,external_work,dissipated";
    for (const auto& probe : scene.probes)
      stats << ',' << probe.name << "_x," << probe.name << "_y," << probe.name << "_z";
    for (const auto& h : scene.handles) stats << ',' << h.name << "_fx," << h.name << "_fy," << h.name << "_fz";
    for (const auto& c : scene.colliders) stats << ',' << c.name << "_fx," << c.name << "_fy," << c.name << "_fz";
    stats << '\n';
  }
  stats.precision(17);

  // tears.csv: one row per fracture disk once it has finished growing (DESIGN.md).
  Tearing* tearing = nullptr;
  for (const auto& e : system.extensions())
    if (auto* t = dynamic_cast<Tearing*>(e.get())) tearing = t;
  // breaks.csv: where each elastic pair broke (the midpoint of its segment), for crack
  // surfaces and their roughness.
  std::ofstream tears, breaks;
  if (tearing) {
    tears.open(dir / "tears.csv", std::ios::out | mode);
    breaks.open(dir / "breaks.csv", std::ios::out | mode);
    if (!resumed) {
      tears << "step,time,cx,cy,cz,ax,ay,az,radius,rigidity,source,pairs_touched,pairs_broken\n";
      breaks << "step,x,y,z,id_a,id_b,by_cut\n";
    }
    tears.precision(17);
    breaks.precision(17);
  }
  auto write_tears = [&]() {
    if (!tearing) return;
    const Real to_scene = 1 / system.sim_scale();
    for (const TearRecord& t : tearing->take_finished()) {
      const Vec3 c = t.disk.centre * to_scene;
      tears << t.step << ',' << t.time << ',' << c.x() << ',' << c.y() << ',' << c.z() << ',' << t.disk.axis.x() << ','
            << t.disk.axis.y() << ',' << t.disk.axis.z() << ',' << t.disk.radius * to_scene << ',' << t.disk.rigidity
            << ',' << t.source << ',' << t.pairs_touched << ',' << t.pairs_broken << '\n';
    }
    tears.flush();
    const auto& all = tearing->breaks();
    for (; r.breaks_written < all.size(); ++r.breaks_written) {
      const auto& b = all[r.breaks_written];
      const Vec3 m = b.midpoint * to_scene;
      breaks << b.step << ',' << m.x() << ',' << m.y() << ',' << m.z() << ',' << b.a << ',' << b.b << ',' << b.by_cut
             << '\n';
    }
    breaks.flush();
  };

  r.step_ms.reserve(control.end_time > 0 ? static_cast<std::size_t>(control.end_time / scene.solver.dt) + 1
                                         : static_cast<std::size_t>(control.end_step));
  StatisticsMap extension_stats;
  std::optional<RunGuard> guard = resumed_guard;
  // Records the first instability; true when the run is to stop at it.
  auto unstable = [&](const std::string& what) {
    if (r.status == "ok") {
      r.status = "unstable";
      r.diagnostic = what;
      if (progress) std::cerr << "\n";
      std::cerr << "sph: unstable at " << what << (continue_when_unstable ? " (going on: --on-unstable continue)" : "")
                << "\n";
    }
    return !continue_when_unstable;
  };

  // Writes a stats row and then, unless the energy check stops the run, the frame. Returns
  // false when the run is to stop.
  auto write_output = [&]() {
    const ParticleSet& p = system.particles();
    extension_stats.clear();
    for (const auto& e : system.extensions()) e->add_statistics(system, extension_stats);
    auto stat = [&](const char* key) {
      const auto it = extension_stats.find(key);
      return it == extension_stats.end() ? 0.0 : it->second;
    };
    std::string energy_diagnostic;
    if (!guard) guard.emplace(system, stat("elastic_energy"));
    const bool energy_ok = guard->within_energy_budget(system, stat("elastic_energy"), &energy_diagnostic);
    stats << system.step_count() << ',' << system.time() << ',' << system.dt() << ',' << p.size() << ','
          << kinetic_energy(p) << ',' << stat("elastic_energy") << ',' << max_speed(p) << ','
          << stat("broken_pairs") << ',' << stat("disks") << ',' << stat("pieces") << ',' << system.particles_emitted()
          << ',' << system.particles_drained() << ',' << (r.steps_since_row ? r.ms_since_row / r.steps_since_row : 0.0)
          << ',' << system.potential_energy() << ',' << system.external_work() << ',' << stat("dissipated");
    for (ParticleId id : r.probe_id) {
      const auto it = std::find(p.id.begin(), p.id.end(), id);
      if (it == p.id.end()) {
        stats << ",nan,nan,nan";  // the probed particle was drained
      } else {
        const Vec3& x = p.position[it - p.id.begin()];
        stats << ',' << x.x() << ',' << x.y() << ',' << x.z();
      }
    }
    auto write_force = [&](const Vec3& f) { stats << ',' << f.x() << ',' << f.y() << ',' << f.z(); };
    for (std::size_t h = 0; h < scene.handles.size(); ++h) write_force(system.handle_load(h));
    for (std::size_t c = 0; c < scene.colliders.size(); ++c) write_force(system.collider_load(c));
    stats << '\n';
    stats.flush();
    write_tears();
    r.ms_since_row = 0;
    r.steps_since_row = 0;
    if (!energy_ok && unstable(energy_diagnostic)) return false;

    char name[32];
    const io::Frame frame = make_frame(system);
    if (write_vtp) {
      std::snprintf(name, sizeof name, "frame_%06d.vtp", r.frame_index);
      io::write_vtp((dir / "frames" / name).string(), frame);
      r.pvd_entries.emplace_back(system.time(), std::string("frames/") + name);
    }
    if (write_ply) {
      std::snprintf(name, sizeof name, "frame_%06d.ply", r.frame_index);
      io::write_ply((dir / "frames" / name).string(), frame);
      if (!write_vtp) r.pvd_entries.emplace_back(system.time(), std::string("frames/") + name);
    }
    io::write_pvd((dir / "frames.pvd").string(), r.pvd_entries);
    ++r.frame_index;
    return true;
  };

  const auto wall_start = std::chrono::steady_clock::now();
  const double wall_before = r.wall_s;  // a resumed run's wall time before the checkpoint
  // The whole state, written then renamed, so a crash leaves the previous checkpoint whole.
  auto write_checkpoint = [&]() {
    const auto c0 = std::chrono::steady_clock::now();
    ++r.checkpoints;
    write_tears();  // a checkpoint between stats rows takes the finished disks' records
    stats.flush();
    r.stats_bytes = fs::file_size(dir / "stats.csv");
    r.tears_bytes = tearing ? fs::file_size(dir / "tears.csv") : 0;
    r.breaks_bytes = tearing ? fs::file_size(dir / "breaks.csv") : 0;
    r.wall_s = wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    r.has_guard = guard.has_value();
    r.version = build_info().dump();
    StateWriter w;
    w.section("sph checkpoint");
    w(kCheckpointVersion), w(r);
    if (guard) guard->save_state(w);
    system.save_state(w);
    io::write_file_atomically((dir / kCheckpointFile).string(), w.data());
    // (The file holds the time of the checkpoints before this one.)
    r.checkpoint_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count();
  };

  bool go_on = resumed ? r.status == "ok" || continue_when_unstable : write_output();
  const long first = system.step_count(), kill_after = kill_after_step();
  const bool timed = control.end_time > 0;
  if (timed) system.set_time_limit(control.end_time);
  ProgressBar bar = timed ? ProgressBar::for_time(control.end_time, progress, system.time())
                          : ProgressBar(control.end_step, progress, first);
  for (long s = first; s < control.end_step && !reached(system, control.end_time) && go_on; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    system.step();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.step_ms.push_back(ms);
    r.ms_since_row += ms;
    ++r.steps_since_row;
    const double dt = system.dt();
    if (system.step_count() == 1) r.dt_first = r.dt_min = r.dt_max = dt;
    r.dt_min = std::min(r.dt_min, dt), r.dt_max = std::max(r.dt_max, dt);
    if (system.adaptive_dt() && system.allowed_dt() < scene.solver.dt) ++r.dt_limited_by[system.last_limit().what];
    const bool last = s + 1 == control.end_step || reached(system, control.end_time);
    // Every step, so the diagnostic names the step where the first bad value appeared; after
    // the first instability (with --on-unstable continue) only the frames go on.
    // Between stats rows the energy check leaves out the elastic energy (the extension's
    // pass would cost a step): a lower bound, so it cannot stop a sound run, and a blow-up's
    // kinetic energy still shows within a step or two.
    std::string what;
    const auto g0 = std::chrono::steady_clock::now();
    const bool bad = r.status == "ok" && !guard->check_step(system, &what);
    r.guard_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - g0).count();
    if (bad && unstable(what)) break;
    if ((s + 1) % every == 0 || last) go_on = write_output();
    if (go_on && control.checkpoint_every > 0 && ((s + 1) % control.checkpoint_every == 0 || last)) write_checkpoint();
    if (timed) bar.update_time(system.time(), s + 1);
    else bar.update(s + 1);
    if (s + 1 == kill_after) {
      stats.flush();
      std::raise(SIGKILL);
    }
  }
  bar.finish();
  const double wall_s =
      wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  std::vector<double> sorted = r.step_ms;
  std::sort(sorted.begin(), sorted.end());
  const double median_ms = sorted.empty() ? 0 : sorted[sorted.size() / 2];
  const ParticleSet& p = system.particles();
  nlohmann::json counts = {{"total", p.size()}};
  for (std::size_t m = 0; m < system.materials().size(); ++m)
    counts[system.materials()[m].name] = std::count(p.material.begin(), p.material.end(), static_cast<int>(m));
  const PhaseTimes& t = system.phase_times();
  const double per_step = system.step_count() > 0 ? 1000.0 / system.step_count() : 0;
  char hash_hex[17];
  std::snprintf(hash_hex, sizeof hash_hex, "%016llx", static_cast<unsigned long long>(state_hash(p)));
  if (extension_stats.empty())  // a resumed run that took no step
    for (const auto& e : system.extensions()) e->add_statistics(system, extension_stats);
  auto stat = [&](const char* key) {
    const auto it = extension_stats.find(key);
    return it == extension_stats.end() ? 0.0 : it->second;
  };
  nlohmann::json summary = {
      {"scene", scene.name},
      {"version", build_info()},
      {"particles", counts},
      {"steps", system.step_count()},
      {"dt", system.step_count() > 0 ? r.dt_first : system.dt()},  // the first step (the fixed one)
      {"dt_min", system.step_count() > 0 ? r.dt_min : system.dt()},
      {"dt_max", system.step_count() > 0 ? r.dt_max : system.dt()},
      {"dt_policy", system.adaptive_dt() ? "adaptive" : "fixed"},
      {"sim_time", system.time()},
      {"wall_s", wall_s},
      {"ms_per_step", median_ms},
      {"threads", omp_get_max_threads()},
      {"broken_pairs", stat("broken_pairs")},
      {"disks", stat("disks")},
      {"pieces", stat("pieces")},
      {"emitted", system.particles_emitted()},
      {"drained", system.particles_drained()},
      {"fluid_passes", system.has_fluid_passes()},
      {"neighbour_rebuilds", system.skin_lists().rebuilds()},  // Verlet candidate rebuilds (the hash phase's cost)
      {"phase_ms_per_step",
       {{"hash", t.hash * per_step},
        {"density", t.density * per_step},
        {"elastic", t.state * per_step},
        {"tearing", t.topology * per_step},
        {"forces", t.forces * per_step},
        {"integrate", t.integrate * per_step},
        {"emit_drain", t.emit * per_step}}},
      {"state_hash", hash_hex},
      {"status", r.status},
  };
  if (tearing) {
    summary["crack_roughness"] = stat("crack_roughness");  // in kernel supports h
    summary["crack_pairs"] = stat("crack_pairs");
    summary["largest_piece"] = stat("largest_piece");  // particles
    summary["second_piece"] = stat("second_piece");
    const Tearing::CrackDirection crack = tearing->crack_direction();
    summary["crack_direction"] = {{"direction", {crack.direction.x(), crack.direction.y(), crack.direction.z()}},
                                  {"pairs", crack.pairs},
                                  {"linearity", crack.linearity}};
  }
  if (guard && guard->checks_energy()) summary["energy_excess"] = guard->worst_excess();  // (energy - budget) / margin, largest seen
  summary["guard_ms_per_step"] = system.step_count() > 0 ? r.guard_ms / system.step_count() : 0.0;
  if (system.adaptive_dt()) summary["dt_limited_by"] = r.dt_limited_by;  // steps each criterion cut below dt
  if (resumed) summary["resumed_from_step"] = first;
  if (r.checkpoints > 0) {
    summary["checkpoints"] = r.checkpoints;
    summary["checkpoint_ms"] = r.checkpoint_ms / r.checkpoints;  // mean time to write one
    summary["checkpoint_bytes"] = fs::file_size(dir / kCheckpointFile);
  }
  if (r.status != "ok") summary["diagnostic"] = r.diagnostic;
  write_text_atomically(dir / "summary.json", summary.dump(2) + "\n");
  std::printf("%s: %s, %zu particles, %ld steps, %.3f s simulated in %.2f s wall (%.3f ms/step median), output in %s\n",
              scene.name.c_str(), r.status.c_str(), p.size(), system.step_count(), system.time(), wall_s, median_ms,
              dir.string().c_str());
  return r.status == "ok" ? kExitOk : kExitUnstable;
}

// A fixed step past the explicit limit of the initial state (the limits of the adaptive
// step at C = 1: fluids/time_step.cpp) will very likely blow up: say so before the run.
void warn_if_past_step_limit(const System& system) {
  if (system.adaptive_dt()) return;
  const StepLimit limit = system.stable_step();
  if (!(system.dt() > limit.dt)) return;
  std::fprintf(stderr,
               "sph: warning: solver.dt = %.4g s is past the estimated explicit limit %.4g s of the %s (%.3g times it): "
               "the run will very likely go unstable; \"dt_policy\": \"adaptive\" chooses a stable step\n",
               system.dt(), limit.dt, limit.what.c_str(), system.dt() / limit.dt);
}

// solver.fluid_precision "single" where the scalar force pass runs changes nothing: say so.
void warn_if_precision_unused(const System& system) {
  if (!system.scene().solver.single_precision_forces || system.single_precision_forces_apply()) return;
  std::fprintf(stderr,
               "sph: warning: solver.fluid_precision \"single\" has no effect on this scene: it applies to the "
               "vectorised force pass, which needs every material in SPH pressure with one viscosity (and an AVX2 "
               "build); the forces stay double\n");
}

// Frame files (frame_NNNNNN.*) numbered `first` or later, and any file left under a
// temporary name, removed: what a run wrote after its checkpoint.
void remove_frames_from(const fs::path& frames, int first) {
  if (!fs::is_directory(frames)) return;
  for (const auto& entry : fs::directory_iterator(frames)) {
    const std::string name = entry.path().filename().string();
    const bool temporary = name.size() > 4 && name.compare(name.size() - 4, 4, ".tmp") == 0;
    int number = -1;
    if (name.rfind("frame_", 0) == 0 && name.size() > 12) number = std::atoi(name.substr(6, 6).c_str());
    if (temporary || number >= first) fs::remove(entry.path());
  }
}

// A text file cut back to its first `bytes` (the rows written after a checkpoint go).
void truncate_file(const fs::path& path, std::uint64_t bytes) {
  if (!fs::exists(path)) throw InputError(path.string(), "missing (the checkpoint needs its first " +
                                                             std::to_string(bytes) + " bytes)");
  if (fs::file_size(path) < bytes)
    throw InputError(path.string(), "shorter than at the checkpoint (" + std::to_string(bytes) + " bytes)");
  fs::resize_file(path, bytes);
}

}  // namespace

int run_system(System& system, const std::string& out_dir, const RunControl& control) {
  RunnerState r;
  r.control = control;
  return run_loop(system, fs::path(out_dir), std::move(r), std::nullopt, false);
}

int resume_command(const std::string& run_dir, const ResumeOptions& o) {
  std::unique_ptr<System> system;
  RunnerState r;
  std::optional<RunGuard> guard;
  const fs::path dir(run_dir);
  try {
    if (o.threads > 0) omp_set_num_threads(o.threads);
    const fs::path file = dir / kCheckpointFile;
    if (!fs::is_directory(dir)) throw InputError(run_dir, "no such run folder");
    if (!fs::exists(file))
      throw InputError(file.string(), "no checkpoint (start the run with --checkpoint-every N to make one)");
    StateReader in(read_text(file), file.string());
    in.section("sph checkpoint");
    std::uint32_t version = 0;
    in(version);
    if (version != kCheckpointVersion)
      throw InputError(file.string(), "checkpoint format " + std::to_string(version) + ", this build reads " +
                                          std::to_string(kCheckpointVersion));
    in(r);
    if (r.version != build_info().dump())
      std::cerr << "sph: warning: the checkpoint was written by another build; the resumed run may not have the "
                   "same bits as an uninterrupted one\n";
    const Scene scene = load_scene((dir / "scene.json").string(), default_material_registry());
    system = build_system(scene);
    if (r.has_guard) {
      guard.emplace(*system, 0.0);
      guard->load_state(in);
    }
    system->load_state(in);
    if (!in.at_end()) throw InputError(file.string(), "damaged (bytes left after the state)");
    const long at = system->step_count();
    if (o.steps || o.duration) {
      const RunEnd end = resolve_end(scene, o.steps, o.duration);
      r.control.end_step = end.steps, r.control.end_time = end.time;
    }
    if (r.control.end_time > 0 && r.control.end_time < system->time())
      throw InputError("--duration", "the checkpoint is at t = " + std::to_string(system->time()) + " s, past " +
                                         std::to_string(r.control.end_time) + " s");
    if (r.control.end_step < at)
      throw InputError("--steps", "the checkpoint is at step " + std::to_string(at) + ", past step " +
                                      std::to_string(r.control.end_step));
    if (o.continue_when_unstable) r.control.continue_when_unstable = *o.continue_when_unstable;
    r.control.progress = o.progress;
    // What the run wrote after the checkpoint goes; frames.pvd lists the frames kept.
    remove_frames_from(dir / "frames", r.frame_index);
    truncate_file(dir / "stats.csv", r.stats_bytes);
    if (fs::exists(dir / "tears.csv") || r.tears_bytes) truncate_file(dir / "tears.csv", r.tears_bytes);
    if (fs::exists(dir / "breaks.csv") || r.breaks_bytes) truncate_file(dir / "breaks.csv", r.breaks_bytes);
    fs::remove(dir / "summary.json");
    io::write_pvd((dir / "frames.pvd").string(), r.pvd_entries);
    if (o.progress) std::cerr << "sph: resuming " << scene.name << " at step " << at << " of " << r.control.end_step << "\n";
  } catch (const std::exception& e) {
    return report_error(e);
  }
  try {
    return run_loop(*system, dir, std::move(r), guard, true);
  } catch (const std::exception& e) {
    report_error(e);
    return kExitFailure;  // the input was accepted: a failure while running
  }
}

int run_command(const std::string& scene_path, const std::vector<std::string>& sets, const RunOptions& o,
                std::string* out_dir_used) {
  std::unique_ptr<System> system;
  fs::path dir;
  RunEnd end;
  int every = 0;
  std::string format;
  try {
    if (o.threads > 0) omp_set_num_threads(o.threads);
    const MaterialRegistry registry = default_material_registry();
    const Scene scene = load_scene(scene_path, registry, sets);
    end = resolve_end(scene, o.steps, o.duration);
    if (end.steps < 0) throw InputError("--steps", "must be >= 0");
    every = o.every > 0 ? o.every : scene.output.every;
    format = o.format.empty() ? scene.output.format : o.format;
    if (format != "vtp" && format != "ply" && format != "both")
      throw InputError("--format", "expected vtp, ply or both, got '" + format + "'");
    system = build_system(scene, BuildOptions{o.max_particles});
    warn_if_past_step_limit(*system);
    warn_if_precision_unused(*system);
    dir = o.out_dir.empty() ? fs::path("out") / scene.name : fs::path(o.out_dir);
    if (out_dir_used) *out_dir_used = dir.string();
    prepare_out_dir(dir, o.force);
  } catch (const std::exception& e) {
    return report_error(e);
  }
  try {
    return run_system(*system, dir.string(),
                      RunControl{end.steps, end.time, every, format, o.progress, o.continue_when_unstable,
                                 o.checkpoint_every});
  } catch (const std::exception& e) {
    report_error(e);
    return kExitFailure;  // the input was accepted: a failure while running
  }
}

int validate_command(const std::string& scene_path, const std::vector<std::string>& sets, std::uint64_t max_particles) {
  try {
    const MaterialRegistry registry = default_material_registry();
    const Scene scene = load_scene(scene_path, registry, sets);
    const auto system = build_system(scene, BuildOptions{max_particles});
    warn_if_past_step_limit(*system);
    warn_if_precision_unused(*system);
    std::printf("%s: valid, %zu particles\n", scene_path.c_str(), system->particles().size());
    return kExitOk;
  } catch (const std::exception& e) {
    return report_error(e);
  }
}

int diff_command(const std::string& run_a, const std::string& run_b, double tol) {
  try {
    const io::DiffResult r = io::diff_runs(run_a, run_b, tol);
    io::print_diff(std::cout, r, tol);
    return r.equal ? kExitOk : kExitDifferent;
  } catch (const std::exception& e) {
    return report_error(e);
  }
}

}  // namespace sph
