// regbench — the command-line front end. Subcommands are added by the harness.
#include <cstdio>
#include <iostream>
#include <string>

#include "regbench/core/registry.hpp"

namespace {
void print_usage() {
  std::cout << "usage: regbench <command> [options]\n\n"
               "commands:\n"
               "  methods    list the registered registration methods\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    print_usage();
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  if (cmd == "methods") {
    for (const auto* m : regbench::MethodRegistry::instance().list())
      std::cout << m->name << "\t" << m->description << "\n";
    return 0;
  }
  std::cerr << "regbench: unknown command '" << cmd << "' (see regbench --help)\n";
  return 2;
}
