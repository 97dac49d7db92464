// A sensor drops out, not the target: a third radar that sees a target only
// outside the window shared by the other two leaves that target's window; the alignment keeps the
// largest set of sensors with a common window and says in its notes what it left out. Tested on
// the alignment itself, on a registration through it, and through `regbench solve`.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "regbench/core/regbench.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "support/synthetic.hpp"

namespace fs = std::filesystem;

namespace regbench {
namespace {

// Three radars; target 0 is seen by A and B over [0, 500] s and by C only over [600, 1000] s;
// target 1 is seen by all three throughout (so C's biases stay observable).
synth::SyntheticSpec three_radars(double noise) {
  synth::SyntheticSpec s;
  s.sensors = {synth::radar("A", {0, 0, 0}), synth::radar("B", {80e3, 0, 0}),
               synth::radar("C", {40e3, 70e3, 0})};
  s.truth.resize(3);
  s.truth[0][BiasComponent::kRange] = 150.0;
  s.truth[0][BiasComponent::kAzimuth] = 0.3;
  s.truth[1][BiasComponent::kRange] = -120.0;
  s.truth[1][BiasComponent::kAzimuth] = -0.2;
  s.truth[2][BiasComponent::kRange] = 60.0;
  s.truth[2][BiasComponent::kAzimuth] = 0.25;
  s.targets = {{{20e3, -60e3, 0}, {0, 200, 0}}, {{-30e3, 30e3, 0}, {220, 0, 0}}};
  s.duration_s = 1000.0;
  s.noise_scale = noise;
  s.seed = 4;
  return s;
}

Dataset with_dropout(const synth::SyntheticSpec& spec) {
  Dataset d = synth::make_dataset(spec);
  std::vector<Plot> kept;
  for (const Plot& p : d.plots) {
    if (p.target == 0 && p.sensor < 2 && p.time_s > 500.0) continue;
    if (p.target == 0 && p.sensor == 2 && p.time_s < 600.0) continue;
    kept.push_back(p);
  }
  d.plots = kept;
  return d;
}

bool any_note_contains(const AlignedData& a, const std::string& needle) {
  for (const std::string& n : a.notes)
    if (n.find(needle) != std::string::npos) return true;
  return false;
}

TEST(SensorDropout, ASensorWithoutOverlapLeavesTheWindowNotTheTarget) {
  const AlignedData a = align(with_dropout(three_radars(0.0)));
  ASSERT_EQ(a.windows.size(), 2u) << "both targets are used";
  const TargetWindow& w0 = a.windows[0];
  EXPECT_EQ(w0.target, 0);
  EXPECT_EQ(w0.sensors, (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(w0.start_s, 0.0);
  EXPECT_DOUBLE_EQ(w0.end_s, 500.0);
  for (int k = w0.first_epoch; k < w0.first_epoch + w0.num_epochs; ++k)
    EXPECT_EQ(a.sensors[2].present[k], 0.0) << "C takes no part in target 0's window";
  EXPECT_EQ(a.windows[1].sensors, (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(any_note_contains(a, "target 0: C [600, 1000] s shares no time window"));
  EXPECT_TRUE(any_note_contains(a, "left out of this target's window"));
}

TEST(SensorDropout, PartialOverlapKeepsEverySensorInTheCommonWindow) {
  // C over [400, 1000]: all three share [400, 500], and the largest set wins over a longer window.
  Dataset d = synth::make_dataset(three_radars(0.0));
  std::vector<Plot> kept;
  for (const Plot& p : d.plots) {
    if (p.target == 0 && p.sensor < 2 && p.time_s > 500.0) continue;
    if (p.target == 0 && p.sensor == 2 && p.time_s < 400.0) continue;
    kept.push_back(p);
  }
  d.plots = kept;
  const AlignedData a = align(d);
  ASSERT_EQ(a.windows.size(), 2u);
  EXPECT_EQ(a.windows[0].sensors, (std::vector<int>{0, 1, 2}));
  EXPECT_DOUBLE_EQ(a.windows[0].start_s, 400.0);
  EXPECT_DOUBLE_EQ(a.windows[0].end_s, 500.0);
  EXPECT_FALSE(any_note_contains(a, "left out"));
}

TEST(SensorDropout, NoTwoSensorsSharingAWindowDropsOnlyThatTarget) {
  Dataset d = synth::make_dataset(three_radars(0.0));
  std::vector<Plot> kept;
  for (const Plot& p : d.plots) {
    // Target 0: A over [0, 300], B over [400, 700], C over [800, 1000].
    if (p.target == 0 && !((p.sensor == 0 && p.time_s <= 300.0) ||
                           (p.sensor == 1 && p.time_s >= 400.0 && p.time_s <= 700.0) ||
                           (p.sensor == 2 && p.time_s >= 800.0)))
      continue;
    kept.push_back(p);
  }
  d.plots = kept;
  const AlignedData a = align(d);
  ASSERT_EQ(a.windows.size(), 1u);
  EXPECT_EQ(a.windows[0].target, 1);
  EXPECT_TRUE(any_note_contains(a, "target 0: no two sensors that see it share a time window; not used"));
}

TEST(SensorDropout, RegistrationUsesTheRestOfTheTarget) {
  const auto spec = three_radars(0.0);
  const Problem p(with_dropout(spec));
  const std::vector<double> truth = p.layout().to_params(spec.truth);
  auto method = MethodRegistry::instance().create("gls");
  Rng rng(1);
  const Result r = method->solve(p, Budget{}, rng);
  ASSERT_EQ(r.termination, Termination::kConverged) << r.message;
  const std::vector<double> res = method->stated_resolution(p);
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_NEAR(r.params[k], truth[k], res[k]) << p.layout().parameter(static_cast<int>(k)).name;
}

// ---------------------------------------------------------------------------------------------
// Through the CLI.

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SensorDropout, SolveExitsZeroAndSaysWhatWasLeftOut) {
  const fs::path dir = fs::temp_directory_path() / ("regbench_dropout_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Dataset d = with_dropout(three_radars(1.0));
  scenarios::write_sensors_json(d, (dir / "SENSORS.json").string());
  scenarios::write_plots_csv(d, (dir / "PLOTS.csv").string());
  const fs::path result = dir / "RESULT.json";
  const std::string cmd = std::string(REGBENCH_BINARY_DIR) + "/bin/regbench solve --sensors " +
                          (dir / "SENSORS.json").string() + " --plots " + (dir / "PLOTS.csv").string() +
                          " --method gls --out " + result.string() + " 2>" + (dir / "err.txt").string();
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  ASSERT_EQ(WEXITSTATUS(rc), 0) << slurp(dir / "err.txt");
  const nlohmann::json r = nlohmann::json::parse(slurp(result));
  bool said = false;
  for (const auto& note : r.at("alignment_notes"))
    said = said || note.get<std::string>().find("C [600, 1000] s shares no time window") != std::string::npos;
  EXPECT_TRUE(said) << r.at("alignment_notes").dump();
  ASSERT_EQ(r.at("methods").size(), 1u);
  EXPECT_TRUE(r["methods"][0]["ok"].get<bool>()) << r["methods"][0]["message"];
  fs::remove_all(dir);
}

}  // namespace
}  // namespace regbench
