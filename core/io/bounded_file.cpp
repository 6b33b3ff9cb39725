#include "core/io/bounded_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fmt/format.h>

namespace pd::io {

std::string size_text(size_t bytes) {
  if (bytes >= (size_t{1} << 20) && bytes % (size_t{1} << 20) == 0) return fmt::format("{} MiB", bytes >> 20);
  if (bytes >= 1024 && bytes % 1024 == 0) return fmt::format("{} KiB", bytes >> 10);
  return fmt::format("{} bytes", bytes);
}

std::expected<std::string, std::string> read_bounded_file(const std::string& path, size_t max_bytes,
                                                          std::string_view what, std::string_view magic) {
  if (path.empty()) return std::unexpected(fmt::format("no file named (expected {})", what));
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::unexpected(fmt::format("{}: cannot read: {}", path, std::strerror(errno)));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st{};
  if (::fstat(fd, &st) != 0) return std::unexpected(fmt::format("{}: cannot read: {}", path, std::strerror(errno)));
  if (S_ISDIR(st.st_mode)) return std::unexpected(fmt::format("{}: is a folder, not {}", path, what));
  auto too_large = [&] {
    return std::unexpected(fmt::format("{}: larger than {}: too large for {}", path, size_text(max_bytes), what));
  };
  // A regular file says its size (sysfs files claim a page and hold less, hence the read below
  // still stops at the bound rather than trusting st_size).
  if (S_ISREG(st.st_mode) && static_cast<uint64_t>(st.st_size) > max_bytes) return too_large();
  std::string out;
  out.resize(S_ISREG(st.st_mode) ? static_cast<size_t>(st.st_size) : std::min<size_t>(max_bytes, 64 * 1024));
  size_t have = 0;
  // Whether what has been read so far already differs from `magic`.
  auto wrong_magic = [&] {
    const size_t n = std::min(have, magic.size());
    return std::string_view(out.data(), n) != magic.substr(0, n);
  };
  for (;;) {
    if (have == out.size()) {
      if (out.size() > max_bytes) return too_large();
      // One byte past the bound tells "exactly the largest valid size" from "larger".
      out.resize(std::min(max_bytes + 1, std::max<size_t>(out.size() * 2, 4096)));
    }
    const ssize_t n = ::read(fd, out.data() + have, out.size() - have);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return std::unexpected(fmt::format("{}: read failed: {}", path, std::strerror(errno)));
    if (n == 0) break;
    have += static_cast<size_t>(n);
    if (wrong_magic()) break;
  }
  if (wrong_magic() || have < magic.size()) return std::unexpected(fmt::format("{}: not {}", path, what));
  if (have > max_bytes) return too_large();
  out.resize(have);
  return out;
}

}  // namespace pd::io
