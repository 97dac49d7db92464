#include "regbench/scenarios/experiment/sweep.hpp"

#include <cmath>

#include "regbench/core/error.hpp"
#include "regbench/core/geometry.hpp"

namespace regbench::scenarios {

namespace {

double number_of(const ScenarioSpec& spec, const nlohmann::json& v, const std::string& field,
                 const std::string& parameter) {
  if (!v.is_number()) throw InputError(spec.file, 0, field, parameter + " needs a number, got " + excerpt(v.dump()));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(spec.file, 0, field, "value is not a finite number");
  return x;
}

long count_of(const ScenarioSpec& spec, const nlohmann::json& v, const std::string& field,
              const std::string& parameter) {
  const double x = number_of(spec, v, field, parameter);
  if (x != std::floor(x) || x < 1.0 || x > 1e9)
    throw InputError(spec.file, 0, field, parameter + " needs a positive integer, got " + excerpt(v.dump()));
  return static_cast<long>(x);
}

// Site positions of sensors 0 and 1 in the common ENU frame.
Vec3 common_position(const ScenarioSpec& spec, int i, const Geodetic& origin) {
  const Sensor& s = spec.sensors[i].sensor;
  if (spec.frame == FrameKind::kFlatEnu) return s.site.enu;
  return geodetic_to_common_enu(origin, s.site.geodetic);
}

Geodetic default_origin(const ScenarioSpec& spec) {
  return spec.has_origin ? spec.origin : spec.sensors.front().sensor.site.geodetic;
}

void set_baseline(ScenarioSpec& spec, double d, const std::string& field) {
  if (spec.sensors.size() < 2) throw InputError(spec.file, 0, field, "baseline needs two sensors");
  if (d < 0.0) throw InputError(spec.file, 0, field, "baseline must be >= 0");
  Geodetic origin;
  if (spec.frame == FrameKind::kWgs84) {
    origin = default_origin(spec);
    spec.has_origin = true;  // pin the frame so that targets stay where they are
    spec.origin = origin;
  }
  const Vec3 p0 = common_position(spec, 0, origin), p1 = common_position(spec, 1, origin);
  Vec3 dir(p1.x() - p0.x(), p1.y() - p0.y(), 0.0);
  const double len = dir.norm();
  dir = len > 0.0 ? Vec3(dir / len) : Vec3(1.0, 0.0, 0.0);
  const Vec3 mid(0.5 * (p0.x() + p1.x()), 0.5 * (p0.y() + p1.y()), 0.0);
  const Vec3 q0 = mid - 0.5 * d * dir, q1 = mid + 0.5 * d * dir;
  const Vec3 q[2] = {q0, q1};
  const Vec3 p[2] = {p0, p1};
  for (int i = 0; i < 2; ++i) {
    Site& site = spec.sensors[i].sensor.site;
    if (spec.frame == FrameKind::kFlatEnu) {
      site.enu = Vec3(q[i].x(), q[i].y(), site.enu.z());
    } else {
      // The site keeps its height above the ellipsoid; its horizontal position in the common
      // frame is brought onto q by a few fixed-point steps (the local vertical is tilted).
      const double h = site.geodetic.height_m;
      Vec3 guess(q[i].x(), q[i].y(), p[i].z());
      Geodetic g;
      for (int it = 0; it < 5; ++it) {
        g = common_enu_to_geodetic(origin, guess);
        g.height_m = h;
        const Vec3 at = geodetic_to_common_enu(origin, g);
        guess.x() += q[i].x() - at.x();
        guess.y() += q[i].y() - at.y();
        guess.z() = at.z();
      }
      site.geodetic = g;
    }
  }
}

// Applies value at a JSON-pointer-like path with '*' wildcards.
void set_path(nlohmann::json& node, const std::vector<std::string>& parts, std::size_t k,
              const nlohmann::json& value, const std::string& path, const std::string& file,
              const std::string& field, int* hits) {
  if (k == parts.size()) {
    node = value;
    ++*hits;
    return;
  }
  const std::string& key = parts[k];
  const bool last = k + 1 == parts.size();
  if (node.is_array()) {
    if (key == "*") {
      for (auto& e : node) set_path(e, parts, k + 1, value, path, file, field, hits);
      return;
    }
    std::size_t idx = 0;
    bool ok = !key.empty();
    for (char c : key) ok = ok && c >= '0' && c <= '9';
    if (ok) idx = std::stoul(key);
    if (!ok || idx >= node.size())
      throw InputError(file, 0, field,
                       "path " + path + ": '" + key + "' is not an index of an array of " +
                           std::to_string(node.size()));
    set_path(node[idx], parts, k + 1, value, path, file, field, hits);
    return;
  }
  if (node.is_object()) {
    if (key == "*") throw InputError(file, 0, field, "path " + path + ": '*' only matches array elements");
    if (!node.contains(key)) {
      // A new key (e.g. a bias_variation the canonical JSON leaves out while it is off): an object
      // on the way, the value at the end; the re-parse rejects the keys the format does not know.
      if (last) {
        node[key] = value;
        ++*hits;
        return;
      }
      node[key] = nlohmann::json::object();
    }
    set_path(node[key], parts, k + 1, value, path, file, field, hits);
    return;
  }
  throw InputError(file, 0, field, "path " + path + ": '" + key + "' goes below a " + node.type_name());
}

}  // namespace

bool is_convenience_parameter(std::string_view p) {
  return p == "noise_scale" || p == "bias_scale" || p == "baseline" || p == "scans" || p == "targets";
}

double baseline_m(const ScenarioSpec& spec) {
  if (spec.sensors.size() < 2) return 0.0;
  const Geodetic origin = spec.frame == FrameKind::kWgs84 ? default_origin(spec) : Geodetic{};
  const Vec3 d = common_position(spec, 1, origin) - common_position(spec, 0, origin);
  return std::hypot(d.x(), d.y());
}

void apply_parameter(ScenarioSpec& spec, const std::string& parameter, const nlohmann::json& value,
                     const std::string& field) {
  if (parameter == "noise_scale") {
    const double s = number_of(spec, value, field, parameter);
    if (!(s > 0.0)) throw InputError(spec.file, 0, field, "noise_scale must be > 0");
    for (SensorSpec& ss : spec.sensors) {
      ss.sensor.sigma.range_m *= s;
      ss.sensor.sigma.azimuth_deg *= s;
      ss.sensor.sigma.elevation_deg *= s;
      ss.sensor.sigma.height_m *= s;
    }
  } else if (parameter == "bias_scale") {
    const double s = number_of(spec, value, field, parameter);
    if (!(s >= 0.0)) throw InputError(spec.file, 0, field, "bias_scale must be >= 0");
    for (SensorSpec& ss : spec.sensors)
      for (Drawn& d : ss.bias) d.scale(s);
  } else if (parameter == "baseline") {
    set_baseline(spec, number_of(spec, value, field, parameter), field);
  } else if (parameter == "scans") {
    const long n = count_of(spec, value, field, parameter);
    spec.duration_s = static_cast<double>(n) * spec.sensors.at(0).scan_period_s;
  } else if (parameter == "targets") {
    const long n = count_of(spec, value, field, parameter);
    if (spec.targets.size() != 1)
      throw InputError(spec.file, 0, field,
                       "the 'targets' sweep needs exactly one target group (use /targets/N/count)");
    spec.targets[0].count = static_cast<int>(n);
  } else {
    if (parameter.empty() || parameter[0] != '/')
      throw InputError(spec.file, 0, field,
                       "unknown sweep parameter '" + parameter +
                           "' (expected noise_scale, bias_scale, baseline, scans, targets or a path "
                           "like /sensors/*/sigma/range_m)");
    std::vector<std::string> parts;
    std::size_t start = 1;
    while (true) {
      const auto slash = parameter.find('/', start);
      const std::string raw =
          parameter.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
      std::string part;  // JSON pointer escapes: ~1 is '/', ~0 is '~'
      for (std::size_t c = 0; c < raw.size(); ++c) {
        if (raw[c] == '~' && c + 1 < raw.size() && (raw[c + 1] == '0' || raw[c + 1] == '1')) {
          part.push_back(raw[c + 1] == '1' ? '/' : '~');
          ++c;
        } else {
          part.push_back(raw[c]);
        }
      }
      parts.push_back(part);
      if (slash == std::string::npos) break;
      start = slash + 1;
    }
    if (!parts.empty() && (parts[0] == "sweep" || parts[0] == "name"))
      throw InputError(spec.file, 0, field, "path " + parameter + " cannot be swept");
    nlohmann::json j = to_json(spec);
    j.erase("sweep");
    int hits = 0;
    set_path(j, parts, 0, value, parameter, spec.file, field, &hits);
    if (hits == 0) throw InputError(spec.file, 0, field, "path " + parameter + " matches nothing");
    const std::string name = spec.name;
    const std::string file = spec.file;
    spec = parse_scenario(j, file, spec.lines);
    spec.name = name;
    return;
  }
  validate_scenario(spec);
}

int grid_size(const ScenarioSpec& spec) {
  if (!spec.sweep) return 1;
  long n = 1;
  for (const SweepAxis& a : spec.sweep->axes) {
    n *= static_cast<long>(a.values.size());
    if (n > kMaxGridPoints)
      throw InputError(spec.file, 0, "sweep", "more than " + std::to_string(kMaxGridPoints) + " grid points");
  }
  return static_cast<int>(n);
}

std::vector<GridPoint> expand_sweep(const ScenarioSpec& spec) {
  std::vector<GridPoint> out;
  ScenarioSpec base = spec;
  base.sweep.reset();
  if (!spec.sweep) {
    out.push_back(GridPoint{0, "", {}, base});
    return out;
  }
  const auto& axes = spec.sweep->axes;
  const int n = grid_size(spec);
  out.reserve(n);
  for (int g = 0; g < n; ++g) {
    // Mixed radix, first axis slowest.
    std::vector<std::size_t> idx(axes.size());
    int rest = g;
    for (std::size_t a = axes.size(); a-- > 0;) {
      idx[a] = static_cast<std::size_t>(rest) % axes[a].values.size();
      rest /= static_cast<int>(axes[a].values.size());
    }
    GridPoint p;
    p.index = g;
    p.spec = base;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const nlohmann::json& v = axes[a].values[idx[a]];
      p.values.emplace_back(axes[a].parameter, v);
      p.label += (p.label.empty() ? "" : ",") + axes[a].parameter + "=" + (v.is_string() ? v.get<std::string>() : v.dump());
    }
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const std::string field = "sweep.grid[" + std::to_string(a) + "].values[" + std::to_string(idx[a]) + "]";
      try {
        apply_parameter(p.spec, axes[a].parameter, axes[a].values[idx[a]], field);
      } catch (const InputError& e) {
        throw e.context("at sweep point " + std::to_string(g) + " (" + excerpt(p.label) + ")");
      }
    }
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace regbench::scenarios
