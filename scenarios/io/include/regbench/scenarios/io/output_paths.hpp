#pragma once
// Where a command may write: the one check every command makes before it writes anything.
//
// The rules (docs/running.md, "Outputs"):
//  - an output never replaces one of the command's inputs: the two are compared by file identity
//    (device and inode, symbolic links followed), so `--plots p.csv --out ./p.csv` or a link to the
//    input is caught as well as the same name; --force does not lift this; nor is a file the
//    command writes into a directory it fills (`simulate DIR/PLOTS.csv --out DIR --force`);
//  - a directory the command fills, when it exists and is not empty, is refused unless --force;
//    one that exists and is not a directory is refused always;
//  - a single file that must be new (e.g. `simulate --asterix FILE`) is refused when it exists,
//    unless --force; a directory in its place is refused always;
//  - a name that becomes a file or directory name (a scenario's name, a method's label) is one
//    path component: not empty, not "." or "..", no '/', no NUL, so that nothing derived from it
//    leaves the directory it was given.
#include <string>
#include <vector>

namespace regbench::scenarios {

struct OutputTarget {
  enum class Kind {
    kFile,        // replaced atomically when it exists (AtomicFile), e.g. solve --out RESULT.json
    kNewFile,     // refused when it exists, unless force
    kDirectory,   // filled by the command: refused when not empty, unless force
  };
  std::string path;
  std::string option;                // the option that named it ("--out"), for the error
  Kind kind = Kind::kFile;
  bool force = false;
  std::vector<std::string> inputs;   // files (or directories) the output must not be
  std::vector<std::string> files;    // kDirectory: the names the command writes there, none an input
};

// Throws InputError(path, 0, option, why) when the target breaks one of the rules above.
// "-" (standard output) is always allowed.
void check_output(const OutputTarget& target);

// Throws InputError(path, 0, option, why) when `path` is one of `others`, the paths the same
// command also writes (existing or not; links followed): simulate --asterix DIR/PLOTS.csv would
// have had the recording replaced by PLOTS.csv.
void check_distinct_outputs(const std::string& path, const std::string& option, const std::vector<std::string>& others);

// Whether two paths name the same existing file (device and inode; links followed).
bool same_file(const std::string& a, const std::string& b);

// Throws InputError(file, 0, field, why) unless `name` is one path component (the rule above).
void require_path_component(const std::string& name, const std::string& file, const std::string& field);

}  // namespace regbench::scenarios
