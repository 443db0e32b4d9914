// Helpers for tests that drive the `sph` command line (the contract of DESIGN.md).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace sph::test {

struct CommandResult {
  int exit_code = -1;
  std::string out;  // standard output and standard error together
};

inline std::string source_path(const std::string& relative) { return std::string(SPH_SOURCE_DIR) + "/" + relative; }

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// Runs `sph ARGS` through the shell (arguments are passed as written); `env`, when given, is
// put before it (for example `env -u NAME`).
inline CommandResult run_sph(const std::string& args, const std::string& env = "") {
  static int counter = 0;
  const auto log = std::filesystem::temp_directory_path() /
                   ("sph_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".log");
  const std::string cmd = env + (env.empty() ? "" : " ") + SPH_BINARY + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(log);
  std::filesystem::remove(log);
  return r;
}

// A fresh empty folder under the temp directory, removed when the object goes.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path = std::filesystem::temp_directory_path() /
           ("sph_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string str() const { return path.string(); }
};

// stats.csv as columns of numbers, keyed by the header names.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<double> column(const std::string& name) const {
    std::size_t c = 0;
    while (c < header.size() && header[c] != name) ++c;
    std::vector<double> out;
    if (c == header.size()) return out;
    for (const auto& r : rows) out.push_back(r[c]);
    return out;
  }
};

inline Csv read_csv(const std::filesystem::path& p) {
  Csv csv;
  std::ifstream in(p);
  std::string line;
  if (std::getline(in, line)) {
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) csv.header.push_back(cell);
  }
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string cell;
    std::vector<double> row;
    while (std::getline(s, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    csv.rows.push_back(row);
  }
  return csv;
}

}  // namespace sph::test
