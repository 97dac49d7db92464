// regbench methods / regbench help METHOD.
#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/registry.hpp"

namespace regbench::cli {

namespace {
void print_method(const MethodInfo& m) {
  std::cout << m.name << "\n  " << m.description << "\n\n  options (JSON keys, default in brackets):\n";
  std::string line;
  for (char c : m.options_help + "\n") {
    if (c == '\n') {
      if (!line.empty()) std::cout << "    " << line << "\n";
      line.clear();
    } else {
      line += c;
    }
  }
  if (m.options_help.empty()) std::cout << "    (none)\n";
}

const MethodInfo& find_or_throw(const std::string& name) {
  const MethodInfo* m = MethodRegistry::instance().find(name);
  if (!m) MethodRegistry::instance().create(name);  // throws "unknown method ...; known: ..."
  return *MethodRegistry::instance().find(name);
}
}  // namespace

int cmd_methods(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2, {});
  if (a.help) {
    std::cout << "usage: regbench methods [METHOD]\n\n"
                 "Lists the registered methods (name and description); with METHOD, or with --help,\n"
                 "prints the options of a method / of every method. Options are passed as JSON, e.g. in\n"
                 "a scenario's run.methods: {\"name\": \"paper-ga\", \"options\": {\"population\": 50}}.\n\n";
    for (const auto* m : MethodRegistry::instance().list()) {
      print_method(*m);
      std::cout << "\n";
    }
    return 0;
  }
  if (!a.positional.empty()) {
    for (const auto& n : a.positional) print_method(find_or_throw(n));
    return 0;
  }
  for (const auto* m : MethodRegistry::instance().list())
    std::cout << m->name << "\t" << m->description << "\n";
  return 0;
}

int cmd_help(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2, {});
  if (a.help || a.positional.empty()) {
    std::cout << "usage: regbench help METHOD   prints the method's description and options\n"
                 "       regbench <command> --help   a command's options\n";
    return a.positional.empty() && !a.help ? 2 : 0;
  }
  for (const auto& n : a.positional) print_method(find_or_throw(n));
  return 0;
}

}  // namespace regbench::cli
