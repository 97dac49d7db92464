// Recorded data: SENSORS.json + PLOTS.csv → Dataset, the writers, and the error paths.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <thread>

#include "regbench/core/error.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/io/input_files.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

using namespace regbench;
using namespace regbench::scenarios;
namespace fs = std::filesystem;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("regbench_recorded_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    std::ofstream out(p, std::ios::binary);
    out << text;
    return p.string();
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

const char* kSensors2d = R"({
  "dimension": 2, "frame": "enu",
  "sensors": [
    {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05}},
    {"id": "B", "site": [60000, 0, 0], "sigma": {"range_m": 80, "azimuth_deg": 0.1},
     "estimate": ["range", "azimuth", "time"], "bounds": {"range": [-800, 800], "time": [-1, 1]}}
  ]
})";

const char* kPlotsHeader = "sensor,target,time_s,range_m,azimuth_deg\n";

// Reads the pair and returns the InputError (fails when nothing is thrown).
InputError read_error(const std::string& sensors, const std::string& plots) {
  try {
    read_recorded(sensors, plots);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("none");
}

void expect_same_dataset(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.dimension, b.dimension);
  EXPECT_EQ(a.frame, b.frame);
  EXPECT_EQ(a.has_common_origin, b.has_common_origin);
  if (a.has_common_origin) {
    EXPECT_EQ(a.common_origin.lat_deg, b.common_origin.lat_deg);
    EXPECT_EQ(a.common_origin.lon_deg, b.common_origin.lon_deg);
  }
  ASSERT_EQ(a.sensors.size(), b.sensors.size());
  for (std::size_t i = 0; i < a.sensors.size(); ++i) {
    const Sensor &s = a.sensors[i], &t = b.sensors[i];
    EXPECT_EQ(s.id, t.id);
    EXPECT_EQ(s.reference, t.reference);
    EXPECT_EQ(s.free, t.free);
    EXPECT_EQ(s.sigma.range_m, t.sigma.range_m);
    EXPECT_EQ(s.sigma.azimuth_deg, t.sigma.azimuth_deg);
    EXPECT_EQ(s.measurement, t.measurement);
    if (a.dimension == 3 && !s.measures_height()) {
      EXPECT_EQ(s.sigma.elevation_deg, t.sigma.elevation_deg);
    }
    if (s.measures_height()) {
      EXPECT_EQ(s.sigma.height_m, t.sigma.height_m);
      EXPECT_EQ(s.earth_radius_factor, t.earth_radius_factor);
    }
    if (a.frame == FrameKind::kFlatEnu) {
      EXPECT_EQ(s.site.enu, t.site.enu);
    } else {
      EXPECT_EQ(s.site.geodetic.lat_deg, t.site.geodetic.lat_deg);
      EXPECT_EQ(s.site.geodetic.lon_deg, t.site.geodetic.lon_deg);
      EXPECT_EQ(s.site.geodetic.height_m, t.site.geodetic.height_m);
    }
    for (int c = 0; c < kNumBiasComponents; ++c) {
      EXPECT_EQ(s.bounds[c].lower, t.bounds[c].lower);
      EXPECT_EQ(s.bounds[c].upper, t.bounds[c].upper);
    }
  }
  ASSERT_EQ(a.plots.size(), b.plots.size());
  for (std::size_t k = 0; k < a.plots.size(); ++k) {
    const Plot &p = a.plots[k], &q = b.plots[k];
    ASSERT_EQ(p.sensor, q.sensor) << k;
    ASSERT_EQ(p.target, q.target) << k;
    ASSERT_EQ(p.time_s, q.time_s) << k;
    ASSERT_EQ(p.range_m, q.range_m) << k;
    ASSERT_EQ(p.azimuth_deg, q.azimuth_deg) << k;
    if (a.dimension == 3) {
      ASSERT_EQ(p.elevation_deg, q.elevation_deg) << k;
    }
    if (a.sensors[static_cast<std::size_t>(p.sensor)].measures_height()) {
      ASSERT_EQ(p.height_m, q.height_m) << k;
    } else {
      ASSERT_TRUE(std::isnan(q.height_m)) << k;
    }
  }
}

}  // namespace

TEST(RecordedIo, ReadsSensorsAndPlots) {
  TempDir dir;
  const std::string sensors = dir.file("SENSORS.json", kSensors2d);
  // Any row order, string target ids, CRLF endings, a quoted field, a blank line.
  const std::string plots = dir.file(
      "PLOTS.csv",
      "sensor,target,time_s,range_m,azimuth_deg\r\n"
      "B,AF123,5,91000.5,300.25\r\n"
      "A,AF123,0,80000,10.5\r\n"
      "\r\n"
      "\"A\",BA7,0,70000,20\r\n"
      "A,AF123,10,80100,10.6\r\n");
  const RecordedData r = read_recorded(sensors, plots);
  const Dataset& d = r.dataset;
  EXPECT_EQ(d.dimension, 2);
  ASSERT_EQ(d.sensors.size(), 2u);
  EXPECT_TRUE(d.sensors[0].is_free(BiasComponent::kRange));
  EXPECT_TRUE(d.sensors[0].is_free(BiasComponent::kAzimuth));
  EXPECT_FALSE(d.sensors[0].is_free(BiasComponent::kTime));
  EXPECT_TRUE(d.sensors[1].is_free(BiasComponent::kTime));
  EXPECT_EQ(d.sensors[1].bound(BiasComponent::kRange).upper, 800.0);
  EXPECT_EQ(d.sensors[1].bound(BiasComponent::kAzimuth).upper, default_bounds(BiasComponent::kAzimuth).upper);
  ASSERT_EQ(d.plots.size(), 4u);
  EXPECT_EQ(d.plots[0].sensor, 1);
  EXPECT_EQ(d.plots[0].target, 0);  // AF123 first seen
  EXPECT_EQ(d.plots[2].target, 1);  // BA7
  EXPECT_EQ(d.plots[0].range_m, 91000.5);
  EXPECT_EQ(d.plots[0].azimuth_deg, 300.25);
  EXPECT_EQ(r.target_names.at(0), "AF123");
  EXPECT_EQ(r.target_names.at(1), "BA7");
}

TEST(RecordedIo, IntegerTargetIdsAreKept) {
  TempDir dir;
  const std::string sensors = dir.file("SENSORS.json", kSensors2d);
  const std::string plots = dir.file("PLOTS.csv", std::string(kPlotsHeader) + "A,17,0,1000,1\nB,4,0,1000,1\n");
  const RecordedData r = read_recorded(sensors, plots);
  EXPECT_EQ(r.dataset.plots[0].target, 17);
  EXPECT_EQ(r.dataset.plots[1].target, 4);
}

TEST(RecordedIo, ThreeDimensionalDefaults) {
  TempDir dir;
  const std::string sensors = dir.file("SENSORS.json", R"({
    "dimension": 3, "frame": "wgs84", "origin": {"lat_deg": 47, "lon_deg": 8, "height_m": 0},
    "sensors": [
      {"id": "A", "site": {"lat_deg": 47.0, "lon_deg": 7.0, "height_m": 500},
       "sigma": {"range_m": 50, "azimuth_deg": 0.02, "elevation_deg": 0.05}},
      {"id": "ADSB", "site": {"lat_deg": 47.5, "lon_deg": 8.0},
       "sigma": {"range_m": 15, "azimuth_deg": 0.01, "elevation_deg": 0.01}, "reference": true}
    ]})");
  const std::string plots = dir.file("PLOTS.csv",
                                     "target,sensor,time_s,range_m,azimuth_deg,elevation_deg\n"
                                     "1,A,0,100000,45,3.5\n");
  const RecordedData r = read_recorded(sensors, plots);
  EXPECT_TRUE(r.dataset.has_common_origin);
  EXPECT_TRUE(r.dataset.sensors[0].is_free(BiasComponent::kElevation));
  EXPECT_TRUE(r.dataset.sensors[1].reference);
  EXPECT_FALSE(r.dataset.sensors[1].is_free(BiasComponent::kRange));
  EXPECT_EQ(r.dataset.sensors[1].site.geodetic.height_m, 0.0);
  EXPECT_EQ(r.dataset.plots[0].elevation_deg, 3.5);
}

TEST(RecordedIo, CsvErrorsNameFileLineAndField) {
  TempDir dir;
  const std::string sensors = dir.file("SENSORS.json", kSensors2d);
  struct Case {
    std::string csv;
    long line;
    std::string field;
    std::string what;
  };
  const std::string h = kPlotsHeader;
  const std::vector<Case> cases = {
      {h + "A,1,0,1000,1\nA,1,10,1000\n", 3, "", "expected 5 fields, got 4"},
      {h + "A,1,0,1000,1,7\n", 2, "", "expected 5 fields, got 6"},
      {h + "A,1,0,10x00,1\n", 2, "range_m", "not a number"},
      {h + "A,1,0,,1\n", 2, "range_m", "empty"},
      {h + "A,1,nan,1000,1\n", 2, "time_s", "finite"},
      {h + "A,1,0,1000,inf\n", 2, "azimuth_deg", "finite"},
      {h + "A,1,0,1000,1\nC,1,0,1000,1\n", 3, "sensor", "unknown sensor id 'C'"},
      {h + "A,1,0,-5,1\n", 2, "range_m", "negative"},
      {h + "A,1,0,1000,1\nA,1,0,1001,1\n", 3, "time_s", "duplicate plot"},
      {"sensor,target,time_s,range_m\nA,1,0,1000\n", 1, "azimuth_deg", "missing column"},
      {"sensor,target,time_s,range_m,azimuth_deg,snr\n", 1, "snr", "unknown column"},
      {"sensor,target,time_s,time_s,range_m,azimuth_deg\n", 1, "time_s", "twice"},
      {h + "A,1,0,1000,1\n\"A,1,0,1000,1\n", 3, "", "unterminated quote"},
      {"", 0, "header", "empty file"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.csv);
    const std::string plots = dir.file("PLOTS.csv", c.csv);
    const InputError e = read_error(sensors, plots);
    EXPECT_EQ(e.file(), plots);
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.what), std::string::npos) << e.what();
  }
  // 3-D needs the elevation column.
  const std::string s3 = dir.file("S3.json", R"({"dimension": 3, "frame": "enu", "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05, "elevation_deg": 0.05}},
      {"id": "B", "site": [1, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05, "elevation_deg": 0.05}}]})");
  const InputError e = read_error(s3, dir.file("P3.csv", h + "A,1,0,1000,1\n"));
  EXPECT_EQ(e.field(), "elevation_deg");
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(read_error(s3, dir.file("P4.csv", "sensor,target,time_s,range_m,azimuth_deg,elevation_deg\nA,1,0,1000,1,95\n"))
                .field(),
            "elevation_deg");
  // A file that does not exist.
  EXPECT_EQ(read_error(sensors, dir.path("missing.csv")).file(), dir.path("missing.csv"));
}

// One PLOTS.csv specification: every column the reader knows is in it, and the documents a user
// reads (FORMAT.md, the README, docs/running.md) and the unknown-column error quote it as it is.
TEST(RecordedIo, PlotsCsvColumnsAreSpecifiedOnce) {
  const std::string spec = plots_csv_columns();
  for (const char* column : {"sensor", "target", "time_s", "range_m", "azimuth_deg", "elevation_deg", "height_m",
                             "flight_level", "ground_speed_mps", "heading_deg"})
    EXPECT_NE(spec.find(column), std::string::npos) << column;
  for (const char* doc : {"scenarios/FORMAT.md", "README.md", "docs/running.md"}) {
    std::ifstream in(std::string(REGBENCH_SOURCE_DIR) + "/" + doc);
    ASSERT_TRUE(in) << doc;
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_NE(text.str().find(spec), std::string::npos) << doc << " does not quote " << spec;
  }
  TempDir dir;
  const InputError e = read_error(dir.file("SENSORS.json", kSensors2d), dir.file("PLOTS.csv", "sensor,snr\n"));
  EXPECT_NE(e.message().find("expected " + spec), std::string::npos) << e.what();
}

TEST(RecordedIo, SensorsJsonErrorsNameTheField) {
  TempDir dir;
  const std::string plots = dir.file("PLOTS.csv", std::string(kPlotsHeader) + "A,1,0,1000,1\n");
  auto err = [&](const std::string& json) { return read_error(dir.file("SENSORS.json", json), plots); };
  const std::string a = R"({"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05}})";
  const std::string wrap1 = R"({"dimension": 2, "frame": "enu", "sensors": [)";
  struct Case {
    std::string json;
    std::string field;
    std::string what;
  };
  const std::vector<Case> cases = {
      {wrap1 + a + "," + a + "]}", "sensors[1].id", "duplicate"},
      {wrap1 + a + R"(, {"id": "B", "site": [0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05}, "colour": 1}]})",
       "sensors[1].colour", "unknown key"},
      {wrap1 + a + R"(, {"id": "B", "site": [0, 0], "sigma": {"range_m": 0, "azimuth_deg": 0.05}}]})",
       "sensors[1].sigma.range_m", "> 0"},
      {wrap1 + a + R"(, {"id": "B", "site": [0, 0], "sigma": {"azimuth_deg": 0.05}}]})", "sensors[1].sigma.range_m",
       "missing"},
      {wrap1 + a + R"(, {"id": "B", "site": {"lat_deg": 1, "lon_deg": 2}, "sigma": {"range_m": 5, "azimuth_deg": 0.05}}]})",
       "sensors[1].site", "frame is enu"},
      {wrap1 + a + R"(, {"id": "B", "site": [0, 0], "sigma": {"range_m": 5, "azimuth_deg": 0.05}, "estimate": ["range", "rnage"]}]})",
       "sensors[1].estimate[1]", "rnage"},
      {wrap1 + a + R"(, {"id": "B", "site": [0, 0], "sigma": {"range_m": 5, "azimuth_deg": 0.05}, "bounds": {"range": [5, -5]}}]})",
       "sensors[1].bounds.range", "lo < hi"},
      {wrap1 + a + R"(, {"id": "B", "site": [0, 0], "sigma": {"range_m": 5, "azimuth_deg": 0.05}, "reference": "yes"}]})",
       "sensors[1].reference", "true or false"},
      {R"({"dimension": 2, "frame": "enu", "sensors": []})", "sensors", "lists no sensor"},
      {R"({"dimension": 2, "frame": "wgs84", "sensors": []})", "frame", "dimension 3"},
      {R"({"dimension": 2, "frame": "enu", "sensors": [], "version": 1})", "version", "unknown key"},
      {R"({"frame": "enu", "sensors": []})", "dimension", "missing"},
  };
  // One sensor is a degenerate registration, not an error: read (solve says nothing is estimable).
  EXPECT_EQ(read_recorded(dir.file("SENSORS.json", wrap1 + a + "]}"), plots).dataset.sensors.size(), 1u);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.json);
    const InputError e = err(c.json);
    EXPECT_EQ(e.file(), dir.path("SENSORS.json"));
    EXPECT_EQ(e.field(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.what), std::string::npos) << e.what();
  }
  // JSON syntax errors name the line.
  const InputError e = err("{\n  \"dimension\": 2,\n  \"frame\": enu\n}\n");
  EXPECT_EQ(e.line(), 3) << e.what();
}

TEST(RecordedIo, RoundTripOfSimulatedScenarios) {
  TempDir dir;
  for (const std::string& name : {std::string("paper-table1"), std::string("network-3d"), std::string("adsb-reference"),
                                  std::string("ssr-3d")}) {
    SCOPED_TRACE(name);
    const Simulation sim = simulate(load_preset(name), derive_seed(5, 0, 1));
    const std::string sj = dir.path(name + "_SENSORS.json"), pc = dir.path(name + "_PLOTS.csv");
    write_sensors_json(sim.dataset, sj);
    write_plots_csv(sim.dataset, pc);
    const RecordedData back = read_recorded(sj, pc);
    expect_same_dataset(sim.dataset, back.dataset);
    // Writing what was read gives the same bytes.
    const std::string pc2 = dir.path(name + "_PLOTS2.csv");
    write_plots_csv(back.dataset, pc2, &back.target_names);
    std::ifstream f1(pc), f2(pc2);
    std::stringstream s1, s2;
    s1 << f1.rdbuf();
    s2 << f2.rdbuf();
    EXPECT_EQ(s1.str(), s2.str());
  }
  // String target names survive a round trip.
  Dataset d = simulate(load_preset("paper-table1"), 1).dataset;
  std::map<int, std::string> names = {{0, "KLM, 1234 \"heavy\""}};
  const std::string pc = dir.path("names.csv"), sj = dir.path("names.json");
  write_plots_csv(d, pc, &names);
  write_sensors_json(d, sj);
  const RecordedData back = read_recorded(sj, pc);
  EXPECT_EQ(back.target_names.at(0), names.at(0));
  expect_same_dataset(d, back.dataset);
}

TEST(RecordedIo, NoTimeOverlapIsAnErrorWhenBuildingTheProblem) {
  TempDir dir;
  const std::string sensors = dir.file("SENSORS.json", kSensors2d);
  std::string csv = kPlotsHeader;
  for (int k = 0; k < 10; ++k) csv += "A,1," + std::to_string(10 * k) + ",80000,10\n";
  for (int k = 0; k < 10; ++k) csv += "B,1," + std::to_string(500 + 10 * k) + ",90000,300\n";
  const std::string plots = dir.file("PLOTS.csv", csv);
  const RecordedData r = read_recorded(sensors, plots);  // valid as data
  EXPECT_EQ(r.dataset.plots.size(), 20u);
  EXPECT_THROW({ Problem p(r.dataset); }, InputError);
}

// The strict JSON reader: the line of every field (LF, CRLF or a lone CR), and a key given twice
// in one object is an error naming both lines.
TEST(RecordedIo, JsonDocumentsKnowTheLineOfEveryFieldAndRejectDuplicateKeys) {
  for (const std::string eol : {"\n", "\r\n", "\r"}) {
    SCOPED_TRACE(eol == "\n" ? "LF" : eol == "\r" ? "CR" : "CRLF");
    const std::string text = "{" + eol + "  \"a\": 1," + eol + "  \"b\": [" + eol + "    {\"c\": 2}," + eol +
                             "    3" + eol + "  ]" + eol + "}" + eol;
    const JsonDocument doc = parse_json_document(text, "x.json");
    EXPECT_EQ(line_of(doc.lines.get(), "a"), 2);
    EXPECT_EQ(line_of(doc.lines.get(), "b"), 3);
    EXPECT_EQ(line_of(doc.lines.get(), "b[0].c"), 4);
    EXPECT_EQ(line_of(doc.lines.get(), "b[1]"), 5);
    EXPECT_EQ(line_of(doc.lines.get(), "b[0].nonexistent"), 4);  // the nearest enclosing field
    FieldReader root = doc.root();
    try {
      root.at("b").items()[1].as_string();
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), 5) << e.what();
      EXPECT_EQ(e.field(), "b[1]");
    }
    try {
      parse_json_document("{" + eol + "\"a\": 1," + eol + "\"z\": {\"a\": 2}," + eol + "\"a\": 3}", "y.json");
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), 4) << e.what();
      EXPECT_EQ(e.field(), "a");
      EXPECT_NE(std::string(e.what()).find("first at line 2"), std::string::npos) << e.what();
    }
  }
  // Nesting is bounded (field paths would cost memory quadratic in the depth).
  EXPECT_THROW(parse_json_document(std::string(100000, '[') + std::string(100000, ']'), "deep.json"), InputError);
  EXPECT_NO_THROW(parse_json_document(std::string(20, '[') + std::string(20, ']'), "shallow.json"));
  // The same key in different objects is fine.
  EXPECT_NO_THROW(parse_json_document(R"({"a": {"k": 1}, "b": {"k": 2}, "c": [{"k": 1}, {"k": 2}]})", "z.json"));
}

TEST(RecordedIo, LongValuesAreCutInMessages) {
  const std::string v(200000, 'x');
  const std::string cut_long = excerpt(v);
  EXPECT_EQ(cut_long.substr(0, kMaxEcho), v.substr(0, kMaxEcho));
  EXPECT_NE(cut_long.find("(200000 bytes)"), std::string::npos);
  EXPECT_LT(cut_long.size(), kMaxEcho + 30);
  EXPECT_EQ(excerpt("short"), "short");
  // A NUL is shown, not passed on (a terminal or a C string would end the message there): in the
  // value, in a field name, and counted in the length of a long one.
  EXPECT_EQ(excerpt(std::string("A\0B", 3)), "A\\0B");
  const InputError nul("f.csv", 2, std::string("id\0x", 4), "bad " + excerpt(std::string("\0", 1)));
  EXPECT_EQ(std::string(nul.what()), "f.csv:2: field 'id\\0x': bad \\0");
  EXPECT_EQ(std::strlen(nul.what()), std::string(nul.what()).size());
  const std::string nuls = excerpt(std::string(200, '\0'));
  EXPECT_EQ(nuls.substr(0, 2 * kMaxEcho), [] {
    std::string shown;
    for (std::size_t i = 0; i < kMaxEcho; ++i) shown += "\\0";
    return shown;
  }());
  EXPECT_NE(nuls.find("(200 bytes)"), std::string::npos);
  // Never cuts a UTF-8 sequence: 'é' is two bytes.
  std::string accents = "a";  // then two-byte characters from byte 1: byte kMaxEcho is inside one
  for (int i = 0; i < 100; ++i) accents += "\xC3\xA9";
  const std::string cut = excerpt(accents);
  const auto ellipsis = cut.find("\xE2\x80\xA6");
  ASSERT_NE(ellipsis, std::string::npos);
  EXPECT_EQ((ellipsis - 1) % 2, 0u) << "cut inside a character";
  // The JSON syntax error of a 200 kB token is short too.
  try {
    parse_json_document("{\"a\": " + std::string(200000, 't') + "}", "big.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_LT(std::string(e.what()).size(), 600u) << e.what();
  }
}

// Plausible ranges are checked where the value is read, with its line; gating drops the rows.
TEST(RecordedIo, ImplausiblePlotRowsAreErrorsWarningsOrGated) {
  const std::vector<Sensor> sensors = [] {
    std::vector<Sensor> s(2);
    s[0].id = "A";
    s[1].id = "B";
    return s;
  }();
  const std::string head = "sensor,target,time_s,range_m,azimuth_deg,elevation_deg\n";
  const std::string good = "A,1,0,50000,10,1\nA,1,10,50000,10,1\nB,1,0,60000,20,1\n";
  auto parse = [&](const std::string& rows, bool gate) {
    std::istringstream in(head + good + rows);
    PlotsReadOptions o;
    o.gate_implausible = gate;
    return parse_plots_csv(in, "P.csv", sensors, 3, o);
  };
  try {
    parse("B,1,10,1e20,20,1\n", false);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 5);
    EXPECT_EQ(e.field(), "range_m");
  }
  {
    const PlotsFile f = parse("B,1,10,2e6,20,1\nB,1,20,60000,20,-30\nA,1,200000,50000,10,1\n", false);
    EXPECT_EQ(f.plots.size(), 6u);  // warned, kept
    ASSERT_EQ(f.implausible.size(), 3u);
    EXPECT_EQ(f.implausible[0].field, "range_m");
    EXPECT_EQ(f.implausible[1].field, "elevation_deg");
    EXPECT_EQ(f.implausible[2].field, "time_s");  // 199,990 s from the rest of A's track
    EXPECT_EQ(f.implausible[2].line, 7);
    EXPECT_EQ(f.gated(), 0);
  }
  {
    const PlotsFile f = parse("B,1,10,2e6,20,1\nB,1,20,60000,20,-30\nA,1,200000,50000,10,1\nB,1,30,1e20,20,1\n", true);
    EXPECT_EQ(f.plots.size(), 3u);
    EXPECT_EQ(f.gated(), 4);
    ASSERT_EQ(f.lines.size(), 3u);
    EXPECT_EQ(f.lines[2], 4);
  }
}

// Outputs: a failed write leaves the target untouched and no temporary file.
TEST(RecordedIo, AtomicFileLeavesNothingBehindOnFailure) {
  TempDir dir;
  const std::string target = dir.path("out.txt");
  write_file_atomically(target, "old");
  {
    AtomicFile f(target);
    f.stream() << "half";
  }  // destroyed without commit
  std::ifstream in(target);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "old");
  for (const auto& e : fs::directory_iterator(dir.path(".")))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  EXPECT_THROW(write_file_atomically(dir.path("."), "x"), InputError);  // a directory
  EXPECT_THROW(write_file_atomically("/dev/full", "x"), InputError);    // streamed, and it fails
  EXPECT_TRUE(fs::is_character_file("/dev/full"));
}

namespace {

// A PLOTS.csv text of `rows` rows (several pieces of the parallel reader), with every kind of line
// break, blank lines and target ids that first appear late in the file.
std::string many_rows(int rows) {
  std::ostringstream os;
  os << "\xEF\xBB\xBF" << "sensor,target,time_s,range_m,azimuth_deg\r\n";
  const char* breaks[] = {"\n", "\r\n", "\r"};
  for (int i = 0; i < rows; ++i) {
    os << (i % 2 ? "B" : "A") << ",T" << (i * 7919L) % (1 + i / 100) << "," << i / 2 << "." << i % 7 << ","
       << 50000 + i % 1000 << "," << (i % 360) << breaks[i % 3];
    if (i % 97 == 0) os << "  \n";
  }
  return os.str();
}

PlotsFile parse_with(const std::string& text, int threads) {
  std::vector<Sensor> sensors(2);
  sensors[0].id = "A";
  sensors[1].id = "B";
  std::istringstream in(text);
  PlotsReadOptions o;
  o.threads = threads;
  return parse_plots_csv(in, "P.csv", sensors, 2, o);
}

// Two reads of one text give the same rows, lines, target ids and names.
void expect_same_rows(const PlotsFile& a, const PlotsFile& b) {
  ASSERT_EQ(a.plots.size(), b.plots.size());
  EXPECT_EQ(a.lines, b.lines);
  EXPECT_EQ(a.target_names, b.target_names);
  for (std::size_t k = 0; k < a.plots.size(); ++k) {
    ASSERT_EQ(a.plots[k].target, b.plots[k].target) << k;
    ASSERT_EQ(a.plots[k].time_s, b.plots[k].time_s) << k;
    ASSERT_EQ(a.plots[k].azimuth_deg, b.plots[k].azimuth_deg) << k;
  }
}

}  // namespace

// The file read in parallel pieces gives the serial read's rows, lines, target ids and names.
TEST(RecordedIo, ParallelReadIsTheSerialRead) {
  const std::string text = many_rows(40000);
  ASSERT_GT(text.size(), 4u << 16);  // enough for four pieces
  const PlotsFile one = parse_with(text, 1);
  ASSERT_EQ(one.plots.size(), 40000u);
  for (int threads : {2, 3, 4}) {
    SCOPED_TRACE(threads);
    expect_same_rows(parse_with(text, threads), one);
  }
  // Line numbers count every break kind once (\r\n included) and the blank lines.
  EXPECT_EQ(one.lines.front(), 2);
  const long blanks_before_last = 39999 / 97 + 1;
  EXPECT_EQ(one.lines.back(), 2 + 39999 + blanks_before_last);
}

// A regular file is read where it is mapped, in blocks of 16 MiB that end at a line break: the same
// rows and lines as the stream, for a file of more than one block and for a last line without its
// break.
TEST(RecordedIo, MappedFileReadIsTheStreamRead) {
  TempDir dir;
  std::vector<Sensor> sensors(2);
  sensors[0].id = "A";
  sensors[1].id = "B";
  PlotsReadOptions o;
  o.threads = 2;
  std::string text = many_rows(720000);
  ASSERT_GT(text.size(), std::size_t{1} << 24);  // more than one block
  for (const bool trailing_break : {true, false}) {
    SCOPED_TRACE(trailing_break ? "last line ends" : "last line without its break");
    if (!trailing_break) text.erase(text.find_last_not_of("\r\n ") + 1);
    const std::string path = dir.file(trailing_break ? "P1.csv" : "P2.csv", text);
    expect_same_rows(read_plots_csv(path, sensors, 2, o), parse_with(text, 2));
  }
}

// The first error in file order is reported, with its line, however many pieces found one.
TEST(RecordedIo, ParallelReadReportsTheFirstError) {
  std::string text = many_rows(40000);
  auto line_start = [&](long line) {
    std::size_t pos = 0;
    for (long l = 1; l < line; ++l) {
      pos = text.find_first_of("\r\n", pos);
      pos += (text[pos] == '\r' && text[pos + 1] == '\n') ? 2 : 1;
    }
    return pos;
  };
  const std::size_t late = line_start(38000), early = line_start(30000);
  text.replace(late, 1, "Z");   // an unknown sensor, late
  text.replace(early, 1, "Q");  // and one earlier, in another piece
  for (int threads : {1, 2, 4}) {
    try {
      parse_with(text, threads);
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), 30000) << threads;
      EXPECT_EQ(e.field(), "sensor");
    }
  }
}

namespace {

// A stream of PLOTS.csv rows that never ends (a header, then one plot a second forever).
class EndlessPlots : public std::streambuf {
 protected:
  int_type underflow() override {
    line_ = row_ == 0 ? std::string(kPlotsHeader) : "A,1," + std::to_string(row_) + ",80000,10\n";
    ++row_;
    setg(line_.data(), line_.data(), line_.data() + line_.size());
    return traits_type::to_int_type(line_[0]);
  }

 private:
  std::string line_;
  long row_ = 0;
};

}  // namespace

// A pipe's data may never end: a reader stops at its limit of bytes with an error naming it
// (read_plots_csv sets kMaxPipeBytes for a pipe; here a small limit shows the mechanism on an
// endless stream), and a pipe of finite data is read as the file would be.
TEST(RecordedIo, AnEndlessPipeIsRefusedAtTheByteLimit) {
  TempDir dir;
  const SensorsFile sf = read_sensors_json(dir.file("SENSORS.json", kSensors2d));
  EndlessPlots endless;
  std::istream in(&endless);
  PlotsReadOptions options;
  options.max_bytes = 1 << 20;
  try {
    parse_plots_csv(in, "<(feed)", sf.sensors, sf.dimension, options);
    FAIL() << "an endless stream was read to its end";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "<(feed)");
    EXPECT_NE(e.message().find("more than"), std::string::npos) << e.what();
  }
  // A FIFO with an end is read like the file.
  const std::string fifo = dir.path("plots.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(is_pipe(fifo));
  EXPECT_FALSE(is_pipe(dir.file("plain.csv", "x")));
  std::thread writer([&] { std::ofstream(fifo) << kPlotsHeader << "A,1,0,80000,10\nB,1,0,70000,20\n"; });
  const PlotsFile pf = read_plots_csv(fifo, sf.sensors, sf.dimension);
  writer.join();
  EXPECT_EQ(pf.plots.size(), 2u);
  EXPECT_GT(kMaxPipeBytes, std::uintmax_t{1} << 30);  // a day of a national network fits
}

// The real limit, on a real FIFO, without 2 GiB on disk or in memory: a writer thread streams a
// header and then blank lines of spaces (which the reader skips, keeping nothing) until the reader
// gives up. read_plots_csv must refuse the pipe after kMaxPipeBytes, not before (every byte up to
// the limit is read) and not much after (at most one block of the reader, 16 MiB, beyond it).
TEST(RecordedIo, AFifoIsRefusedAfterKMaxPipeBytes) {
  TempDir dir;
  const SensorsFile sf = read_sensors_json(dir.file("SENSORS.json", kSensors2d));
  const std::string fifo = dir.path("endless.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::signal(SIGPIPE, SIG_IGN);  // the writer learns of the reader's end from EPIPE
  std::uintmax_t written = 0;
  std::thread writer([&] {
    const int fd = ::open(fifo.c_str(), O_WRONLY);
    if (fd < 0) return;
    std::string chunk(1 << 20, ' ');
    for (std::size_t k = 4095; k < chunk.size(); k += 4096) chunk[k] = '\n';
    const std::string header = kPlotsHeader;
    for (const std::string* piece = &header;; piece = &chunk) {
      std::size_t done = 0;
      while (done < piece->size()) {
        const ssize_t n = ::write(fd, piece->data() + done, piece->size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          ::close(fd);
          return;
        }
        done += static_cast<std::size_t>(n);
        written += static_cast<std::uintmax_t>(n);
      }
    }
  });
  try {
    read_plots_csv(fifo, sf.sensors, sf.dimension);
    ADD_FAILURE() << "an endless FIFO was read to its end";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), fifo);
    EXPECT_NE(e.message().find(std::to_string(kMaxPipeBytes >> 20) + " MiB"), std::string::npos) << e.what();
  }
  ::close(::open(fifo.c_str(), O_RDONLY | O_NONBLOCK));  // unblocks a writer still opening, if any
  writer.join();
  std::signal(SIGPIPE, SIG_DFL);
  EXPECT_GT(written, kMaxPipeBytes);
  EXPECT_LT(written, kMaxPipeBytes + (std::uintmax_t{64} << 20));  // the reader's block and the pipe's buffer
}
