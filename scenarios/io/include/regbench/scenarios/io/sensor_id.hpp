#pragma once
// A sensor's id as every reader of one takes it: SENSORS.json and scenario specs (recorded.hpp's
// sensor fields) and the import's sites file, whose ids become SENSORS.json's. A non-empty string
// without a comma, a quote, a NUL or a line break: it is a PLOTS.csv field and is passed on as a C
// string (messages, file names), which a NUL would cut short.
#include <string>

#include "regbench/scenarios/io/json_fields.hpp"

namespace regbench::scenarios {

// The id held by `f`; an InputError naming f's file, line and field otherwise.
std::string read_sensor_id(const FieldReader& f);

}  // namespace regbench::scenarios
