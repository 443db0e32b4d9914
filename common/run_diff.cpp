#include "common/run_diff.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <limits>
#include <ostream>
#include <unordered_map>

namespace sph::io {

namespace fs = std::filesystem;

namespace {

struct Compared {
  double deviation;  // |a - b|, +inf for NaN against anything not bit-identical
  bool differs;      // beyond tol
};

Compared compare_real(double a, double b, double tol) {
  if (std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b)) return {0, false};
  if (std::isnan(a) || std::isnan(b)) return {std::numeric_limits<double>::infinity(), true};
  const double d = std::abs(a - b);
  if (tol == 0) return {std::isnan(d) ? std::numeric_limits<double>::infinity() : d, true};
  if (std::isnan(d)) return {std::numeric_limits<double>::infinity(), true};  // inf - inf
  return {d, !(d <= tol)};
}

Compared compare_int(std::int64_t a, std::int64_t b, double tol) {
  if (a == b) return {0, false};
  const double d = std::abs(static_cast<double>(a) - static_cast<double>(b));
  return {d, !(d <= tol)};
}

std::string list_ids(const std::vector<ParticleId>& ids) {
  std::string s;
  const std::size_t shown = std::min<std::size_t>(ids.size(), 5);
  for (std::size_t k = 0; k < shown; ++k) s += (k ? ", " : "") + std::to_string(ids[k]);
  if (ids.size() > shown) s += ", ...";
  return s;
}

std::vector<std::string> frame_files(const std::string& run) {
  if (!fs::is_directory(run)) throw InputError(run, "not a folder");
  const fs::path dir = fs::path(run) / "frames";
  if (!fs::is_directory(dir)) throw InputError(run, "not a run folder (no frames/ folder)");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string ext = e.path().extension().string();
    if (ext == ".vtp" || ext == ".ply") files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

FrameDeviation diff_frames(const std::string& file, const Frame& a, const Frame& b, double tol,
                           std::vector<std::string>& problems) {
  FrameDeviation fd;
  fd.file = file;
  auto problem = [&](const std::string& what) {
    problems.push_back(file + ": " + what);
    fd.equal = false;
  };

  const Compared t = compare_real(a.time, b.time, tol);
  if (t.differs) problem("time " + std::to_string(a.time) + " s vs " + std::to_string(b.time) + " s");

  // Match particles: pairs (index in a, index in b), and the id to report for each.
  std::vector<std::pair<std::size_t, std::size_t>> match;
  std::vector<ParticleId> match_id;
  const FrameArray* ida = a.find("id");
  const FrameArray* idb = b.find("id");
  auto usable = [](const FrameArray* x) { return x && x->integer && x->components == 1; };
  if (usable(ida) && usable(idb)) {
    std::unordered_map<ParticleId, std::size_t> in_b;
    in_b.reserve(b.size());
    for (std::size_t j = 0; j < b.size(); ++j)
      if (!in_b.emplace(idb->ints[j], j).second) problem("duplicate id " + std::to_string(idb->ints[j]) + " in run B");
    std::vector<ParticleId> only_a, only_b;
    std::vector<char> seen(b.size(), 0);
    std::unordered_map<ParticleId, char> in_a;
    in_a.reserve(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      const ParticleId id = ida->ints[i];
      if (!in_a.emplace(id, 1).second) {
        problem("duplicate id " + std::to_string(id) + " in run A");
        continue;
      }
      auto it = in_b.find(id);
      if (it == in_b.end()) { only_a.push_back(id); continue; }
      seen[it->second] = 1;
      match.emplace_back(i, it->second);
      match_id.push_back(id);
    }
    for (std::size_t j = 0; j < b.size(); ++j)
      if (!seen[j] && in_b.at(idb->ints[j]) == j) only_b.push_back(idb->ints[j]);
    if (!only_a.empty())
      problem(std::to_string(only_a.size()) + " particle(s) only in run A (id " + list_ids(only_a) + ")");
    if (!only_b.empty())
      problem(std::to_string(only_b.size()) + " particle(s) only in run B (id " + list_ids(only_b) + ")");
  } else {
    if (ida || idb) problem("no usable integer \"id\" array in both frames; matching particles by index");
    if (a.size() != b.size())
      problem(std::to_string(a.size()) + " particles vs " + std::to_string(b.size()));
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      match.emplace_back(i, i);
      match_id.push_back(usable(ida) ? ida->ints[i] : static_cast<ParticleId>(i));
    }
  }

  bool worst_differs = false;
  auto consider = [&](const Compared& c, const std::string& array, ParticleId id) {
    if (c.differs) {
      ++fd.differing;
      fd.equal = false;
    }
    if (c.deviation > fd.max_deviation || (c.differs && !worst_differs && c.deviation == fd.max_deviation)) {
      fd.max_deviation = c.deviation;
      fd.array = array;
      fd.worst_id = id;
      worst_differs = c.differs;
    }
  };

  for (std::size_t m = 0; m < match.size(); ++m) {
    const auto [i, j] = match[m];
    for (int d = 0; d < 3; ++d) consider(compare_real(a.points[3 * i + d], b.points[3 * j + d], tol), "points", match_id[m]);
  }
  for (const FrameArray& x : a.arrays) {
    if (x.name == "id") continue;
    const FrameArray* y = b.find(x.name);
    if (!y) continue;
    if (x.components != y->components || x.integer != y->integer) {
      problem("array \"" + x.name + "\" has a different shape or type in the two runs");
      continue;
    }
    const std::size_t nc = x.components;
    for (std::size_t m = 0; m < match.size(); ++m) {
      const auto [i, j] = match[m];
      for (std::size_t d = 0; d < nc; ++d) {
        const std::size_t ka = i * nc + d, kb = j * nc + d;
        consider(x.integer ? compare_int(x.ints[ka], y->ints[kb], tol) : compare_real(x.reals[ka], y->reals[kb], tol),
                 x.name, match_id[m]);
      }
    }
  }
  return fd;
}

DiffResult diff_runs(const std::string& run_a, const std::string& run_b, double tol) {
  DiffResult r;
  const auto fa = frame_files(run_a), fb = frame_files(run_b);
  for (const auto& f : fa)
    if (!std::binary_search(fb.begin(), fb.end(), f)) r.problems.push_back("frame " + f + " only in run A");
  for (const auto& f : fb)
    if (!std::binary_search(fa.begin(), fa.end(), f)) r.problems.push_back("frame " + f + " only in run B");
  if (fa.size() != fb.size())
    r.problems.push_back(std::to_string(fa.size()) + " frames in run A, " + std::to_string(fb.size()) + " in run B");

  for (const auto& f : fa) {
    if (!std::binary_search(fb.begin(), fb.end(), f)) continue;
    const Frame a = read_frame((fs::path(run_a) / "frames" / f).string());
    const Frame b = read_frame((fs::path(run_b) / "frames" / f).string());
    r.frames.push_back(diff_frames(f, a, b, tol, r.problems));
  }
  r.equal = r.problems.empty() &&
            std::all_of(r.frames.begin(), r.frames.end(), [](const FrameDeviation& d) { return d.equal; });
  return r;
}

void print_diff(std::ostream& out, const DiffResult& r, double tol) {
  for (const auto& f : r.frames) {
    out << f.file << "  max deviation " << f.max_deviation;
    if (!f.array.empty()) out << " (" << f.array << ", id " << f.worst_id << ")";
    if (f.differing) out << "  " << f.differing << " value(s) beyond tol";
    out << "\n";
  }
  for (const auto& p : r.problems) out << "difference: " << p << "\n";
  out << (r.equal ? "equal" : "different") << " (tol " << tol << ")\n";
}

}  // namespace sph::io
