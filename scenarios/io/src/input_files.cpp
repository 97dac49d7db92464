#include "regbench/scenarios/io/input_files.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>

#include "regbench/core/error.hpp"

namespace regbench::scenarios {

void require_input_file(const std::string& path, const std::string& field) {
  if (path.empty()) throw InputError("", 0, field, "empty file name");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw InputError(path, 0, field, std::string("cannot open file: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw InputError(path, 0, field, "is a directory, not a file");
  if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode))
    throw InputError(path, 0, field, "is a device or socket, not a file (its data may never end)");
}

bool is_pipe(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode);
}

void refuse_endless_pipe(const std::string& path) {
  throw InputError(path, 0, "",
                   "a pipe that gave more than " + std::to_string(kMaxPipeBytes >> 20) +
                       " MiB (the limit of data read from a pipe; an endless one is refused there): "
                       "write the data to a file and give its name");
}

}  // namespace regbench::scenarios
