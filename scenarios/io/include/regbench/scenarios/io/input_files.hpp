#pragma once
// Which paths a command reads as an input file: a regular file, or a pipe (a FIFO, `<(zcat …)`),
// whose data the reader streams. A directory is refused with "is a directory"; a device or socket
// (/dev/zero, /dev/urandom: endless data, read until memory runs out) is refused too. Every reader
// that opens a file by its path calls this first, so CLI, Python and scenario files share it.
//
// A pipe has no length known in advance, and its data may never end (`<(yes)`, a feed looping
// forever): every reader stops at kMaxPipeBytes of one and refuses it with an error naming the
// limit, instead of reading until memory runs out. A regular file is read whatever its size.
#include <cstdint>
#include <string>

namespace regbench::scenarios {

// 2 GiB: an ASTERIX recording from a pipe is held in memory (a day of a national network is under
// 1 GB), a PLOTS.csv is indexed row by row (a day's 12 M plots are under 1 GB of text).
inline constexpr std::uintmax_t kMaxPipeBytes = std::uintmax_t{1} << 31;

// Whether `path` is a pipe (FIFO; symbolic links followed).
bool is_pipe(const std::string& path);
// The InputError for a pipe that gave more than kMaxPipeBytes.
[[noreturn]] void refuse_endless_pipe(const std::string& path);

// Throws InputError(path, 0, field, why) unless `path` names an existing regular file or FIFO
// (symbolic links followed).
void require_input_file(const std::string& path, const std::string& field = "");

}  // namespace regbench::scenarios
