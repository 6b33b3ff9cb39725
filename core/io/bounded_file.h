#pragma once
// Reading a whole input file that a person named on the command line (a configuration, a key,
// a descriptor, a recording), with the mistakes people make turned into one clear error each
// instead of an exception: a folder where a file belongs, a file that is not there or not
// readable, and a file with no end (/dev/zero, a device) or far larger than any valid input,
// which is read no further than `max_bytes` (the largest valid input of its kind).
#include <cstddef>
#include <expected>
#include <string>
#include <string_view>

namespace pd::io {

// `what` names the kind of file for the errors, with its article: "a rig configuration".
// Errors start with the path: "PATH: is a folder, not a rig configuration",
// "PATH: cannot read: No such file or directory", "PATH: larger than 1 MiB: too large for a rig
// configuration". Pipes and devices are read too (a process substitution is a pipe).
// With `magic`, a file that does not start with it is refused as soon as its first bytes are
// read ("PATH: not WHAT"), before the rest of a large file or an endless device is read.
std::expected<std::string, std::string> read_bounded_file(const std::string& path, size_t max_bytes,
                                                          std::string_view what, std::string_view magic = {});

// "4096 bytes", "64 KiB", "1 MiB": for the messages.
std::string size_text(size_t bytes);

}  // namespace pd::io
