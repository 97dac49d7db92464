#include "regbench/scenarios/solve/window_parts.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>

#include "regbench/core/error.hpp"
#include "regbench/core/version.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/solve/fnv1a.hpp"
#include "regbench/scenarios/solve/solve.hpp"

namespace regbench::scenarios {

namespace {

// FNV-1a over the data a part was solved on (fnv1a.hpp), as 16 hex digits.
class Checksum : public Fnv1a {
 public:
  std::string hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(value()));
    return text;
  }
};

std::string data_checksum(const Dataset& dataset, const SolveRequest& request) {
  Checksum sum;
  const std::string sensors = sensors_to_json(dataset).dump();
  sum.add(sensors.data(), sensors.size());
  for (const Plot& p : dataset.plots) {
    sum.add_value(p.sensor), sum.add_value(p.target);
    for (double v : {p.time_s, p.range_m, p.azimuth_deg, p.elevation_deg, p.height_m}) sum.add_value(v);
  }
  for (const ReportedVelocity& v : request.alignment.short_track.reported)
    sum.add_value(v.ground_speed_mps), sum.add_value(v.heading_deg);
  return sum.hex();
}

// The first key of `a` (an object) whose value differs from b's, "" when equal.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b) {
  for (const auto& [key, value] : a.items())
    if (!b.contains(key) || b.at(key) != value) return key;
  for (const auto& [key, value] : b.items())
    if (!a.contains(key)) return key;
  return "";
}

}  // namespace

WindowPart read_window_part(const std::string& path) {
  WindowPart part{read_json_document(path)};
  FieldReader root = part.document.root();
  root.at("regbench");
  FieldReader body = root.at("window_part");
  body.at("shard").as_string();
  if (!body.at("request").is_object()) body.at("request").fail("expected an object");
  body.at("windows").items();
  body.done();
  root.done();
  return part;
}

nlohmann::json window_fingerprint(const WindowedSolve& solve, const Dataset& dataset, const SolveRequest& request) {
  nlohmann::json methods = nlohmann::json::array();
  for (const MethodSpec& m : request.methods)
    methods.push_back({{"name", m.name}, {"label", m.id()}, {"options", m.options}});
  nlohmann::json sensors = nlohmann::json::array();
  for (const Sensor& s : dataset.sensors) sensors.push_back(s.id);
  return {{"methods", methods},
          {"seed", request.seed},
          {"max_evaluations", request.max_evaluations},
          {"alignment", alignment_mode_name(request.alignment.mode)},
          {"window_s", solve.options().window_s},
          {"overlap_s", solve.options().overlap_s},
          {"windows", solve.count()},
          {"sensors", sensors},
          {"plots", dataset.plots.size()},
          {"data_fnv1a", data_checksum(dataset, request)}};
}

nlohmann::json solve_window_part(const WindowedSolve& solve, const Dataset& dataset, const SolveRequest& request,
                                 const WindowShard& shard) {
  nlohmann::json records = nlohmann::json::array();
  for (const std::string& r : solve_records(solve, solve.shard_windows(shard), request.window_executor))
    records.push_back(nlohmann::json::parse(r));
  return {{"regbench", build_identity()},
          {"window_part",
           {{"shard", std::to_string(shard.index) + "/" + std::to_string(shard.count)},
            {"request", window_fingerprint(solve, dataset, request)},
            {"windows", records}}}};
}

std::vector<std::string> records_from_parts(const std::vector<WindowPart>& parts, const WindowedSolve& solve,
                                            const Dataset& dataset, const SolveRequest& request) {
  const nlohmann::json mine = window_fingerprint(solve, dataset, request);
  std::map<int, std::string> seen;  // block K → its file
  int blocks = 0;
  std::vector<std::string> records;
  for (const WindowPart& part : parts) {
    FieldReader body = part.document.root().at("window_part");
    FieldReader request_field = body.at("request");
    const std::string key = first_difference(request_field.json(), mine);
    if (!key.empty()) {
      const bool has = request_field.json().contains(key);
      const std::string theirs = has ? request_field.json().at(key).dump() : "absent";
      const std::string ours = mine.contains(key) ? mine.at(key).dump() : "absent";
      (has ? request_field.at(key) : request_field)
          .fail((has ? std::string() : "'" + key + "' ") + "differs from this solve's: the part has " +
                excerpt(theirs) + ", this solve " + excerpt(ours) +
                " (a part must come from the same data, methods and window options)");
    }
    FieldReader shard_field = body.at("shard");
    const WindowShard shard = [&] {
      try {
        return parse_window_shard(shard_field.as_string(), "shard");
      } catch (const InputError& e) {
        shard_field.fail(e.message());
      }
    }();
    if (blocks != 0 && shard.count != blocks)
      shard_field.fail("block of " + std::to_string(shard.count) + ", the other parts are blocks of " +
                       std::to_string(blocks));
    blocks = shard.count;
    if (!seen.emplace(shard.index, part.document.file).second)
      shard_field.fail("block " + std::to_string(shard.index) + " given twice (also " + seen[shard.index] + ")");
    const std::vector<long> expected = solve.shard_windows(shard);
    const std::vector<FieldReader> windows = body.at("windows").items();
    if (windows.size() != expected.size())
      body.at("windows").fail("block " + std::to_string(shard.index) + "/" + std::to_string(shard.count) + " holds " +
                              std::to_string(expected.size()) + " windows, the part " + std::to_string(windows.size()));
    for (std::size_t i = 0; i < windows.size(); ++i) {
      solve.check_record(windows[i]);
      if (windows[i].json().at("index").get<long>() != expected[i])
        windows[i].fail("expected window " + std::to_string(expected[i]) + " here (block " +
                        std::to_string(shard.index) + "/" + std::to_string(shard.count) + ")");
      records.push_back(windows[i].json().dump());
    }
  }
  for (int k = 1; k <= blocks; ++k)
    if (!seen.count(k))
      throw InputError("", 0, "window parts",
                       "block " + std::to_string(k) + "/" + std::to_string(blocks) + " missing: give every part");
  return records;
}

}  // namespace regbench::scenarios
