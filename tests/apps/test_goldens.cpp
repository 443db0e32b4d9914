// Regression against the golden records in tests/golden/ (tests/golden/README.md): every scene
// in scenes/fluids/ runs for the record's step count, and its stats.csv rows (all but the
// timing column) and final state hash must equal the record bit for bit: numbers are
// compared as the exact text sph writes (17 significant digits, which round-trips a double).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <nlohmann/json.hpp>

#include "cli_helpers.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHowToRegenerate =
    "If this change is meant to alter results, regenerate the goldens with\n"
    "  scripts/regenerate-goldens.sh build/apps/sph\n"
    "and say in the commit why the results changed (tests/golden/README.md).";

// Scenes with golden records, as "FOLDER/NAME" (scenes/FOLDER/NAME.json). A fluid scene's
// record is tests/golden/NAME.json, any other's tests/golden/FOLDER/NAME.json.
std::vector<std::string> scenes_in(const std::string& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(source_path("scenes/" + folder)))
    if (e.path().extension() == ".json") names.push_back(folder + "/" + e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}
std::vector<std::string> fluid_scenes() { return scenes_in("fluids"); }
std::vector<std::string> golden_scenes() {
  auto all = scenes_in("fluids");
  for (const char* folder : {"elastic", "tearing"})
    for (const auto& s : scenes_in(folder)) all.push_back(s);
  return all;
}
std::string golden_of(const std::string& scene) {
  const auto slash = scene.find('/');
  const std::string folder = scene.substr(0, slash), name = scene.substr(slash + 1);
  return folder == "fluids" ? "tests/golden/" + name + ".json" : "tests/golden/" + folder + "/" + name + ".json";
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream s(line);
  while (std::getline(s, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

TEST(Goldens, EveryFluidSceneHasAGoldenAndEveryGoldenAScene) {
  EXPECT_GE(fluid_scenes().size(), 6u);
  EXPECT_GE(scenes_in("elastic").size(), 5u);
  for (const auto& scene : golden_scenes())
    EXPECT_TRUE(fs::exists(source_path(golden_of(scene))))
        << "scenes/" << scene << ".json has no golden record " << golden_of(scene) << ".\n"
        << kHowToRegenerate;
  EXPECT_GE(scenes_in("tearing").size(), 5u);
  for (const std::string folder : {"elastic", "tearing"})
    for (const auto& e : fs::directory_iterator(source_path("tests/golden/" + folder))) {
      if (e.path().extension() != ".json") continue;
      EXPECT_TRUE(fs::exists(source_path("scenes/" + folder + "/" + e.path().filename().string())))
          << "golden " << folder << "/" << e.path().filename() << " has no scene in scenes/" << folder
          << "/ (remove it)";
    }
  for (const auto& e : fs::directory_iterator(source_path("tests/golden"))) {
    if (e.path().extension() != ".json") continue;
    EXPECT_TRUE(fs::exists(source_path("scenes/fluids/" + e.path().filename().string())))
        << "golden " << e.path().filename() << " has no scene in scenes/fluids/ (remove it)";
  }
}

// The records are the bits of a build for kRecordsArch (CMake's SPH_ARCH default). A build for
// another instruction set (SPH_ARCH=x86-64, without AVX2) runs the scalar passes, which sum
// the same terms in another order. Its fluid and elastic runs must agree with the records
// within kOtherArchTolerance of each column's largest magnitude plus kOtherArchFloor (SI
// units; for the columns that are zero but for rounding, such as a body's elastic energy at
// rest, 1e-32 to 1e-29 J). So must a tearing run's rows before its first break. After it, a
// last bit moves some pair across its threshold a step earlier or later, and the runs part:
// the tear is then held to its record in what it amounts to, the counts (broken pairs, disks,
// pieces) and the energies within kOtherArchTear of the column's largest magnitude (plus one
// for a count), its step, time and particle counts as before. The rest of such a row is not
// compared: the largest speed follows a single fragment, and a symmetric scene's sideways
// handle load takes its sign from rounding.
constexpr std::string_view kRecordsArch = "x86-64-v3";
constexpr double kOtherArchTolerance = 1e-9, kOtherArchFloor = 1e-12;
// Measured on 2026-12-24 (SPH_ARCH=x86-64): 8 of the 10 tearing records within 1e-9 even so;
// the 24k tears broke 2.4% and 0.9% more pairs, their kinetic energy 1.4% and 1.0% lower,
// their dissipated energy 2.2% and 2.5% higher (tests/golden/README.md).
constexpr double kOtherArchTear = 0.05;
bool records_arch() { return std::string_view(SPH_ARCH_NAME) == kRecordsArch; }
bool is_tear_count(std::string_view column) {
  return column == "broken_pairs" || column == "disks" || column == "pieces";
}
bool is_energy(std::string_view column) {
  return column == "kinetic_energy" || column == "elastic_energy" || column == "potential_energy" ||
         column == "external_work" || column == "dissipated";
}
// The columns that count steps and particles: held to the tight tolerance in every row.
bool is_bookkeeping(std::string_view column) {
  return column == "step" || column == "time" || column == "dt" || column == "particles" || column == "emitted" ||
         column == "drained";
}

class GoldenScene : public ::testing::TestWithParam<std::string> {};

TEST_P(GoldenScene, MatchesItsRecordBitForBit) {
  const std::string scene = GetParam(), name = scene.substr(scene.find('/') + 1);
  const fs::path golden_path = source_path(golden_of(scene));
  if (!fs::exists(golden_path)) GTEST_SKIP() << "no golden (reported by EveryFluidSceneHasAGolden...)";
  const auto golden = nlohmann::json::parse(read_text(golden_path));
  const int steps = golden.at("steps").get<int>(), every = golden.at("every").get<int>();
  const int threads = golden.value("threads", 1);
  const bool exact = records_arch();

  TempDir dir("golden_" + name);
  const auto r = run_sph("run " + source_path("scenes/" + scene + ".json") + " --out " + dir.str() +
                         " --steps " + std::to_string(steps) + " --every " + std::to_string(every) +
                         " --threads " + std::to_string(threads) + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.out;

  std::ifstream in(dir.path / "stats.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const auto header = split(line);
  const auto& columns = golden.at("columns");
  const auto& rows = golden.at("rows");
  // The header, less ms_step, must be the recorded columns.
  std::vector<std::size_t> kept;
  std::vector<std::string> kept_names;
  for (std::size_t c = 0; c < header.size(); ++c)
    if (header[c] != "ms_step") kept.push_back(c), kept_names.push_back(header[c]);
  ASSERT_EQ(kept_names, columns.get<std::vector<std::string>>())
      << name << ": stats.csv columns differ from the golden record.\n" << kHowToRegenerate;

  // Each column's scale for the comparison of another instruction set's run: its largest
  // magnitude in the record.
  std::vector<double> scale(kept.size(), 0);
  for (const auto& want : rows)
    for (std::size_t k = 0; k < kept.size(); ++k)
      scale[k] = std::max(scale[k], std::abs(std::stod(want.at(k).get<std::string>())));
  const auto broken_column = std::find(kept_names.begin(), kept_names.end(), "broken_pairs");
  const auto same = [&](const std::string& got, const std::string& expected, std::size_t k, bool torn) {
    if (exact || got == expected) return got == expected;  // (also "nan" against "nan")
    const double difference = std::abs(std::stod(got) - std::stod(expected));
    const std::string& column = kept_names[k];
    if (!torn || is_bookkeeping(column)) return difference <= kOtherArchTolerance * scale[k] + kOtherArchFloor;
    if (is_tear_count(column)) return difference <= kOtherArchTear * scale[k] + 1;
    if (is_energy(column)) return difference <= kOtherArchTear * scale[k] + kOtherArchFloor;
    return true;  // (the largest speed, loads and probes: not compared once the runs part)
  };
  std::size_t row = 0, differences = 0;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    ASSERT_LT(row, rows.size()) << name << ": more stats.csv rows than the golden's " << rows.size() << ".\n"
                                << kHowToRegenerate;
    ASSERT_EQ(cells.size(), header.size()) << name << ": stats.csv row " << row << " is malformed: " << line;
    const auto& want = rows[row];
    // (Whether the record's tear has begun by this row: its last bit may then part the runs.)
    const bool torn = broken_column != kept_names.end() &&
                      std::stod(want.at(broken_column - kept_names.begin()).get<std::string>()) > 0;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const std::string got = cells[kept[k]], expected = want.at(k).get<std::string>();
      if (!same(got, expected, k, torn) && ++differences <= 20)
        ADD_FAILURE() << name << ": stats.csv row " << row << " (step " << cells[0] << "), column " << kept_names[k]
                      << ": got " << got << ", golden " << expected;
    }
    ++row;
  }
  EXPECT_EQ(row, rows.size()) << name << ": fewer stats.csv rows than the golden's.";

  const auto summary = nlohmann::json::parse(read_text(dir.path / "summary.json"));
  if (exact) {  // (the hash of another instruction set's state differs at the first bit)
    EXPECT_EQ(summary.at("state_hash").get<std::string>(), golden.at("state_hash").get<std::string>())
        << name << ": the final particle state (ids, positions, velocities) differs from the golden record.";
  }
  if (HasFailure())
    ADD_FAILURE() << name << ": differs from " << golden_of(scene) << " (" << differences
                  << " stats cells differ).\n"
                  << kHowToRegenerate;
}

INSTANTIATE_TEST_SUITE_P(Goldens, GoldenScene, ::testing::ValuesIn(golden_scenes()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           if (n.rfind("fluids/", 0) == 0) return n.substr(7);
                           std::replace(n.begin(), n.end(), '/', '_');
                           return n;
                         });

}  // namespace
}  // namespace sph::test
