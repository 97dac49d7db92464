#pragma once
// Which bias components of which sensor are estimated, given beside data whose sensors were made
// by an import (ASTERIX carries no such thing: every radar the import makes estimates range and
// azimuth only). Two forms, applied to the imported sensors in the order given:
//
//   --estimate SENSOR=COMPONENT,...   e.g. B=range,azimuth,range_gain  (components as in
//                                     SENSORS.json's "estimate": range, azimuth, elevation,
//                                     range_gain, time); replaces that sensor's list
//   ESTIMATE.json                     {"note": "…" (optional), "sensors": [{"id": "B",
//                                     "estimate": [...], "bounds": {"range_gain": [lo, hi], …}
//                                     (optional)}]}: SENSORS.json's sensor keys id, estimate and
//                                     bounds, strict (an unknown key is an error)
//
// The template `regbench simulate --asterix` writes beside its recording is an ESTIMATE.json with
// every biased sensor of the scenario, its estimated components and its bounds, so that the round
// trip simulate → import → solve estimates what the scenario does. Elevation is left out of the
// template: the import's radars measure a height, not an elevation, and have no elevation bias.
//
// A sensor id the data do not have, a sensor given twice (in one ESTIMATE.json, or in two
// --estimate options), a repeated or unknown component, and one the sensor cannot have (a reference sensor's, an elevation of a range–azimuth–height sensor) are InputErrors
// naming the option or the file, line and field. So is a bound that cannot be honoured: ESTIMATE.json's
// bounds for a component the sensor does not estimate (its entry's "estimate", or the import's
// default range and azimuth without one), or a later --estimate that leaves a bounded component fixed.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "regbench/core/sensor.hpp"

namespace regbench::scenarios {

// A bound ESTIMATE.json gave: the sensor, the component, and where ("FILE:LINE field 'PATH'").
struct GivenBound {
  std::string sensor;
  BiasComponent component;
  std::string where;
};

void apply_estimate_option(const std::string& value, std::vector<Sensor>& sensors, int dimension);
// Every --estimate value in order (apply_estimate_option), no sensor twice, none leaving a
// component of `bounds_given` fixed.
void apply_estimate_options(const std::vector<std::string>& values, std::vector<Sensor>& sensors, int dimension,
                            const std::vector<GivenBound>& bounds_given = {});
// Returns the bounds the file gave (for apply_estimate_options).
std::vector<GivenBound> apply_estimate_file(const std::string& path, std::vector<Sensor>& sensors, int dimension);
// The ESTIMATE.json of `sensors` (reference sensors and elevation left out, as above).
nlohmann::json estimate_template(const std::vector<Sensor>& sensors, const std::string& note);

}  // namespace regbench::scenarios
