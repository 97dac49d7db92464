# Sourced by the MPI and windowed-solve tests: the environment that lets OpenMPI run here (as root,
# more ranks than cores), a scratch directory $work removed at the end, and the scenario of
# tests/support/two_radars.hpp (two radars 100 km apart, four slow targets between them, 10 s
# scans) as JSON.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# two_radars_spec NAME DURATION_S B_VARIATION [RUN]: the scenario on standard output, B's
# bias_variation and (when given) the run section as JSON objects.
two_radars_spec() {
  cat <<JSON
{"name": "$1", "dimension": 2, "duration_s": $2,
 "sensors": [
  {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
   "bias": {"range_m": {"plus_minus": [100, 400]}, "azimuth_deg": {"plus_minus": [0.1, 1.0]}}, "scan_period_s": 10},
  {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
   "bias": {"range_m": {"plus_minus": [100, 400]}, "azimuth_deg": {"plus_minus": [0.1, 0.9]}},
   "scan_period_s": 10, "scan_phase_s": [0, 10], "bias_variation": $3}],
 "targets": [{"count": 4, "motion": "constant_velocity", "start": {"x_m": [30000, 70000], "y_m": [-90000, -60000]},
              "heading_deg": [-8, 8], "speed_mps": 40}]${4:+,
 \"run\": $4}}
JSON
}
