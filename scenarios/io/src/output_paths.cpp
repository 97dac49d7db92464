#include "regbench/scenarios/io/output_paths.hpp"

#include <sys/stat.h>

#include <filesystem>

#include "regbench/core/error.hpp"

namespace regbench::scenarios {

namespace fs = std::filesystem;

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

void check_output(const OutputTarget& t) {
  if (t.path == "-") return;
  if (t.path.empty()) throw InputError("", 0, t.option, "empty path");
  if (t.path.find('\0') != std::string::npos) throw InputError("", 0, t.option, "the path holds a NUL character");
  std::vector<std::string> written = {t.path};
  for (const std::string& f : t.files) written.push_back((fs::path(t.path) / f).string());
  for (const std::string& out : written)
    for (const std::string& input : t.inputs)
      if (same_file(out, input))
        throw InputError(out, 0, t.option, "is the input " + input + " (the same file); write the output elsewhere");
  std::error_code ec;
  const fs::file_status st = fs::status(t.path, ec);  // links followed
  if (!fs::exists(st)) return;
  const bool force_hint = !t.force;
  switch (t.kind) {
    case OutputTarget::Kind::kFile:
      if (fs::is_directory(st)) throw InputError(t.path, 0, t.option, "is a directory, not a file");
      return;
    case OutputTarget::Kind::kNewFile:
      if (fs::is_directory(st)) throw InputError(t.path, 0, t.option, "is a directory, not a file");
      if (force_hint) throw InputError(t.path, 0, t.option, "exists; use --force to replace it");
      return;
    case OutputTarget::Kind::kDirectory:
      if (!fs::is_directory(st)) throw InputError(t.path, 0, t.option, "exists and is not a directory");
      if (force_hint && !fs::is_empty(t.path, ec))
        throw InputError(t.path, 0, t.option, "is not empty; use --force to write into it anyway");
      return;
  }
}

void check_distinct_outputs(const std::string& path, const std::string& option, const std::vector<std::string>& others) {
  std::error_code ec;
  const fs::path where = fs::weakly_canonical(fs::absolute(path), ec);
  if (ec) return;
  for (const std::string& other : others)
    if (where == fs::weakly_canonical(fs::absolute(other), ec) && !ec)
      throw InputError(path, 0, option, "is " + other + ", which this command writes too; give it another name");
}

void require_path_component(const std::string& name, const std::string& file, const std::string& field) {
  auto bad = [&](const std::string& why) {
    throw InputError(file, 0, field, "'" + excerpt(name) + "' " + why + " (it names files: one path component)");
  };
  if (name.empty()) throw InputError(file, 0, field, "empty (it names files: one path component)");
  if (name.find('\0') != std::string::npos)
    throw InputError(file, 0, field, "holds a NUL character (it names files: one path component)");
  if (name == "." || name == "..") bad("is not a name");
  if (name.find('/') != std::string::npos) bad("holds a '/'");
}

}  // namespace regbench::scenarios
