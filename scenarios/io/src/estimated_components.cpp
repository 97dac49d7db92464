#include "regbench/scenarios/io/estimated_components.hpp"

#include <algorithm>
#include <set>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios {

namespace {

// The sensor of that id; the error lists the ids there are.
Sensor* sensor_of(const std::string& id, std::vector<Sensor>& sensors) {
  const auto it = std::find_if(sensors.begin(), sensors.end(), [&](const Sensor& s) { return s.id == id; });
  if (it != sensors.end()) return &*it;
  std::string ids;
  for (const Sensor& s : sensors) ids += (ids.empty() ? "" : ", ") + s.id;
  throw InputError("no sensor '" + excerpt(id) + "' in the data (its sensors: " + excerpt(ids) + ")");
}

std::string estimated_list(const Sensor& s) {
  std::string list;
  for (BiasComponent c : kAllBiasComponents)
    if (s.is_free(c)) list += (list.empty() ? "" : ", ") + std::string(component_name(c));
  return list.empty() ? "nothing" : list;
}

// A bound on a fixed component cannot be honoured (the bias stays at 0 whatever the bound): an
// error, as every input that cannot be honoured is, not a bound silently ignored.
void check_bounds_estimated(const std::string& id, const std::vector<GivenBound>& given, const Sensor& s,
                            const std::string& option) {
  for (const GivenBound& b : given)
    if (b.sensor == id && !s.is_free(b.component))
      throw InputError("", 0, option, "leaves " + std::string(component_name(b.component)) + " of '" + excerpt(id) +
                                          "' fixed (estimated: " + estimated_list(s) + "), but " + b.where +
                                          " bounds it: estimate it or drop the bound");
}

}  // namespace

void apply_estimate_option(const std::string& value, std::vector<Sensor>& sensors, int dimension) {
  const std::string field = "--estimate";
  const std::size_t eq = value.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("", 0, field, "expected SENSOR=COMPONENT,... (e.g. B=range,azimuth,range_gain), got '" +
                                       excerpt(value) + "'");
  try {
    Sensor& s = *sensor_of(value.substr(0, eq), sensors);
    std::array<bool, kNumBiasComponents> free = {false, false, false, false, false};
    std::size_t start = eq + 1;
    while (start <= value.size()) {
      const std::size_t comma = std::min(value.find(',', start), value.size());
      const std::string name = value.substr(start, comma - start);
      const BiasComponent c = parse_component(name);
      check_estimable(c, s, dimension);
      if (free[static_cast<int>(c)]) throw InputError("component '" + name + "' listed twice");
      free[static_cast<int>(c)] = true;
      start = comma + 1;
    }
    s.free = free;
  } catch (const InputError& e) {
    throw e.in_field(field).context(excerpt(value));
  }
}

void apply_estimate_options(const std::vector<std::string>& values, std::vector<Sensor>& sensors, int dimension,
                            const std::vector<GivenBound>& bounds_given) {
  std::set<std::string> seen;
  for (const std::string& v : values) {
    const std::string id = v.substr(0, v.find('='));
    if (v.find('=') != std::string::npos && !seen.insert(id).second)
      throw InputError("", 0, "--estimate", "sensor '" + excerpt(id) + "' given twice (" + excerpt(v) +
                                                "): give each sensor one --estimate with its whole list");
    apply_estimate_option(v, sensors, dimension);
    check_bounds_estimated(id, bounds_given, *sensor_of(id, sensors), "--estimate");
  }
}

std::vector<GivenBound> apply_estimate_file(const std::string& path, std::vector<Sensor>& sensors, int dimension) {
  std::vector<GivenBound> given;
  const JsonDocument doc = read_json_document(path);
  FieldReader root = doc.root();
  if (!root.is_object()) root.fail("expected {\"sensors\": [{\"id\", \"estimate\", \"bounds\"}, …]}");
  root.value_or("note", std::string());
  std::set<std::string> seen;  // a sensor listed twice: which entry holds would be the file's order
  for (FieldReader r : root.at("sensors").items()) {
    if (!r.is_object()) r.fail("expected {\"id\", \"estimate\", \"bounds\"}");
    FieldReader id = r.at("id");
    if (!seen.insert(id.as_string()).second)
      id.fail("sensor '" + excerpt(id.as_string()) + "' listed twice: give each sensor one entry");
    Sensor* s = nullptr;
    try {
      s = sensor_of(id.as_string(), sensors);
    } catch (const InputError& e) {
      id.fail(e.message());
    }
    if (auto est = r.find("estimate")) s->free = parse_estimate_field(*est, *s, dimension);
    if (auto b = r.find("bounds")) {
      parse_bounds_field(*b, *s);
      for (auto it = b->json().begin(); it != b->json().end(); ++it) {
        const FieldReader f = b->sibling(it.value(), b->child_path(it.key()));
        const BiasComponent c = parse_component(it.key());
        if (!s->is_free(c))
          f.fail("a bound for " + it.key() + ", which '" + excerpt(s->id) + "' does not estimate (estimated: " +
                 estimated_list(*s) + "): add it to \"estimate\" or drop the bound");
        given.push_back({s->id, c, f.file() + ":" + std::to_string(f.line()) + " field '" + f.path() + "'"});
      }
    }
    r.done();
  }
  root.done();
  return given;
}

nlohmann::json estimate_template(const std::vector<Sensor>& sensors, const std::string& note) {
  nlohmann::json list = nlohmann::json::array();
  for (const Sensor& s : sensors) {
    if (s.reference) continue;
    nlohmann::json est = nlohmann::json::array(), bounds = nlohmann::json::object();
    for (BiasComponent c : kAllBiasComponents) {
      if (c == BiasComponent::kElevation || !s.is_free(c)) continue;
      est.push_back(std::string(component_name(c)));
      bounds[std::string(component_name(c))] = {s.bound(c).lower, s.bound(c).upper};
    }
    list.push_back({{"id", s.id}, {"estimate", est}, {"bounds", bounds}});
  }
  return {{"note", note}, {"sensors", list}};
}

}  // namespace regbench::scenarios
