#include "runner/bench_measure.h"

#include <omp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "runner/build.h"

namespace sph::bench {

namespace {

// A field of /proc/self/status in bytes ("VmHWM:  123456 kB"), or -1 if absent.
double proc_status_bytes(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, field.size() + 1, field + ":") == 0) return std::strtod(line.c_str() + field.size() + 1, nullptr) * 1024;
  return -1;
}

// Resets VmHWM to the present resident set (Linux >= 4.0), so the peak is this case's own.
// Where that is refused, the peak inherited from the parent (which builds no system) is only
// its start-up, and a case's growth still shows above it.
void reset_peak_rss() {
  std::ofstream out("/proc/self/clear_refs");
  out << "5";
}

double load_average_1min() {
  std::ifstream in("/proc/loadavg");
  double load = 0;
  in >> load;
  return load;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// What the child does: everything that touches OpenMP happens here.
CaseRun run_case(const BenchCase& c, const std::string& root, int threads, long warmup, long timed) {
  const double load = load_average_1min();
  omp_set_num_threads(threads);
  const auto t_build = std::chrono::steady_clock::now();
  const Scene scene = load_case_scene(c, root);
  reset_peak_rss();
  const double rss_before = proc_status_bytes("VmRSS");
  std::unique_ptr<System> system = build_system(scene);

  CaseRun r;
  r.threads = threads;
  r.load_average = load;
  const ParticleSet& p = system->particles();
  r.particles = static_cast<long>(p.size());
  if (r.particles != c.particles)
    throw std::runtime_error("case " + c.name + ": the scene built " + std::to_string(r.particles) +
                             " particles, the case expects " + std::to_string(c.particles));
  for (std::size_t m = 0; m < system->materials().size(); ++m)
    r.particles_by_material[system->materials()[m].name] =
        std::count(p.material.begin(), p.material.end(), static_cast<std::int32_t>(m));
  r.build_s = ms_since(t_build) / 1e3;

  for (long s = 0; s < warmup; ++s) system->step();
  std::vector<double> step_ms;
  step_ms.reserve(timed);
  const PhaseTimes before = system->phase_times();
  const System& observed = *system;  // (the non-const particles() would void the step's own displacement check)
  double rebuild_sum = 0, no_rebuild_sum = 0;
  for (long s = 0; s < timed; ++s) {
    const long rebuilds = observed.skin_lists().rebuilds();
    const auto t0 = std::chrono::steady_clock::now();
    system->step();
    step_ms.push_back(ms_since(t0));
    if (observed.skin_lists().rebuilds() != rebuilds) {
      ++r.rebuild_steps;
      rebuild_sum += step_ms.back();
    } else {
      no_rebuild_sum += step_ms.back();
    }
  }
  if (r.rebuild_steps > 0) r.rebuild_step_ms_mean = rebuild_sum / static_cast<double>(r.rebuild_steps);
  if (timed > r.rebuild_steps)
    r.no_rebuild_step_ms_mean = no_rebuild_sum / static_cast<double>(timed - r.rebuild_steps);
  const PhaseTimes& after = system->phase_times();
  const double to_ms_per_step = timed > 0 ? 1e3 / static_cast<double>(timed) : 0;
  r.phase_ms = {.hash = (after.hash - before.hash) * to_ms_per_step,
                .density = (after.density - before.density) * to_ms_per_step,
                .state = (after.state - before.state) * to_ms_per_step,
                .topology = (after.topology - before.topology) * to_ms_per_step,
                .forces = (after.forces - before.forces) * to_ms_per_step,
                .integrate = (after.integrate - before.integrate) * to_ms_per_step,
                .emit = (after.emit - before.emit) * to_ms_per_step};
  r.step_ms = spread_of(step_ms);
  r.warmup_steps = warmup;
  r.timed_steps = timed;
  // The resident set first: the peak, read after it, is at least what it was (the kernel
  // reports the peak as at least the present resident set), whatever reading them allocates.
  r.resident_bytes = std::max(0.0, proc_status_bytes("VmRSS") - rss_before);
  r.peak_bytes = std::max(0.0, proc_status_bytes("VmHWM") - rss_before);
  const MemoryUsage held = system->memory_usage();
  for (const auto& [name, bytes] : held.parts()) r.held_bytes[name] = static_cast<double>(bytes);

  // Timings of a run that blew up would measure NaN arithmetic, not the solver.
  for (const Vec3& x : p.position)
    if (!x.allFinite())
      throw std::runtime_error("case " + c.name + ": a position is not finite after " +
                               std::to_string(warmup + timed) + " steps");
  return r;
}

void write_all(int fd, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

std::string read_all(int fd) {
  std::string bytes;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return bytes;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
}

}  // namespace

StepSpread spread_of(std::vector<double> ms) {
  StepSpread s;
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  auto at = [&](double q) {  // linear interpolation between order statistics
    const double pos = q * static_cast<double>(ms.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(pos);
    const std::size_t hi = std::min(lo + 1, ms.size() - 1);
    return ms[lo] + (pos - static_cast<double>(lo)) * (ms[hi] - ms[lo]);
  };
  double sum = 0;
  for (double x : ms) sum += x;
  s.min = ms.front();
  s.p10 = at(0.10);
  s.p25 = at(0.25);
  s.median = at(0.5);
  s.p75 = at(0.75);
  s.p90 = at(0.90);
  s.max = ms.back();
  s.mean = sum / static_cast<double>(ms.size());
  return s;
}

CaseRun measure_case(const BenchCase& c, const std::string& root, int threads, long warmup, long timed) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  std::fflush(nullptr);  // or the child would write the parent's buffered output again
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::close(fds[0]);
    nlohmann::json reply;
    try {
      reply = {{"run", run_case(c, root, threads, warmup, timed)}};
    } catch (const InputError& e) {
      reply = {{"error", e.what()}, {"bad_input", true}};
    } catch (const std::exception& e) {
      reply = {{"error", e.what()}, {"bad_input", false}};
    }
    write_all(fds[1], reply.dump());
    ::close(fds[1]);
    ::_exit(0);  // no static destructors or atexit handlers of the parent's copy
  }
  ::close(fds[1]);
  const std::string bytes = read_all(fds[0]);
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const nlohmann::json reply = nlohmann::json::parse(bytes, nullptr, false);
  if (reply.is_discarded() || !reply.is_object()) {
    const std::string how = WIFSIGNALED(status) ? "was killed by signal " + std::to_string(WTERMSIG(status))
                                                : "exited with status " + std::to_string(WEXITSTATUS(status));
    throw std::runtime_error("case " + c.name + " (" + std::to_string(threads) + " threads): its process " + how +
                             " before reporting");
  }
  if (reply.contains("error")) {
    const std::string message = reply["error"].get<std::string>();
    if (reply["bad_input"].get<bool>()) throw InputError("", message);
    throw std::runtime_error(message);
  }
  return reply["run"].get<CaseRun>();
}

}  // namespace sph::bench
