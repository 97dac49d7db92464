// Uses an installed regbench as an outside project would: lists the registered methods (every
// method of the build must be there, the pagmo ones included, given as arguments) and solves one
// simulated trial of the installed preset "crossing" with a closed-form method and a pagmo one
// (which loads the installed module). Exit 0 only when both estimates lie within 6 CRLB sigma of
// the truth, per component.
#include <cmath>
#include <iostream>
#include <string>

#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/solve/solve.hpp"

int main(int argc, char** argv) {
  using namespace regbench;
  const auto names = MethodRegistry::instance().names();
  for (const auto& n : names) std::cout << n << "\n";
  int status = 0;
  for (int i = 1; i < argc; ++i) {
    if (!MethodRegistry::instance().find(argv[i])) {
      std::cerr << "consumer: method " << argv[i] << " is not registered\n";
      status = 1;
    }
  }
  const scenarios::ScenarioSpec spec = scenarios::load_preset("crossing");
  const scenarios::Simulation sim = scenarios::simulate(spec, scenarios::derive_seed(1, 0, 0));
  scenarios::SolveRequest request;
  request.methods = {{"ls-linear", nlohmann::json::object(), ""},
                     {"pagmo-de", nlohmann::json::object(), ""}};
  request.sensors_file = "<simulated>";
  request.plots_file = "<simulated>";
  const auto solved = scenarios::solve_recorded(sim.dataset, request);
  const auto& result = solved.result;
  const auto truth = scenarios::biases_to_json(sim.dataset.sensors, sim.biases);
  for (const auto& m : result.at("methods")) {
    if (!m.at("ok").get<bool>()) {
      std::cerr << "consumer: " << m.at("method") << " failed: " << m.at("message") << "\n";
      status = 1;
      continue;
    }
    for (const auto& [sensor, comps] : m.at("biases").items()) {
      for (const auto& [field, value] : comps.items()) {
        const auto& sigma = result.at("crlb").at("sigma");
        if (!sigma.contains(sensor) || !sigma.at(sensor).contains(field)) continue;  // not free
        const double err = value.get<double>() - truth.at(sensor).at(field).get<double>();
        const double bound = 6.0 * sigma.at(sensor).at(field).get<double>();
        std::cout << m.at("method").get<std::string>() << " " << sensor << "." << field
                  << " error " << err << " (6 sigma " << bound << ")\n";
        if (!(std::abs(err) <= bound)) status = 1;
      }
    }
  }
  return status;
}
