#pragma once
// Which paths a command reads as an input file: a regular file, or a pipe (a FIFO, `<(zcat …)`),
// whose data the reader streams. A directory is refused with "is a directory"; a device or socket
// (/dev/zero, /dev/urandom: endless data, read until memory runs out) is refused too. Every reader
// that opens a file by its path calls this first, so CLI, Python and scenario files share it.
#include <string>

namespace regbench::scenarios {

// Throws InputError(path, 0, field, why) unless `path` names an existing regular file or FIFO
// (symbolic links followed).
void require_input_file(const std::string& path, const std::string& field = "");

}  // namespace regbench::scenarios
