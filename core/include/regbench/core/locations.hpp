#pragma once
// Where regbench's run-time pieces are. Everything is found from the location of the core library
// itself (dladdr): build/lib/libregbench_core.so in a build tree, <prefix>/<libdir>/ when
// installed. So a build tree and an installed prefix work alike, a relocated install still finds
// its files, and no source path is compiled in.
//
//   <core dir>/regbench/*.so          loadable method modules (see registry.hpp)
//   <data dir>/presets/*.json         scenario presets
//   <data dir>/scripts/*.py           plotting scripts
// with <data dir> = <prefix>/share/regbench, which the build tree mirrors as build/share/regbench.
#include <string>
#include <vector>

namespace regbench {

// The directory holding the core library ("" when it cannot be told).
std::string core_library_directory();

// Where loadable method modules are looked for, in order: $REGBENCH_MODULE_DIR when set;
// <core dir>/regbench; <dir of the executable>/../lib/regbench.
std::vector<std::string> module_directories();

// The shared data directory: $REGBENCH_DATA_DIR when set; else the first of
// <core dir>/<the installed libdir → datadir/regbench path> and <core dir>/../share/regbench that
// exists; "" when none does.
std::string data_directory();

}  // namespace regbench
