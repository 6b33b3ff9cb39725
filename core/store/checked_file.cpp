#include "core/store/checked_file.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

namespace pd::store {
namespace {
constexpr size_t kHeader = 8 + 4 + 8 + 4;
}

std::expected<void, std::string> sync_folder(const std::string& dir) {
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return std::unexpected(fmt::format("{}: cannot open the folder: {}", dir, std::strerror(errno)));
  const bool ok = ::fsync(dfd) == 0;
  const int e = errno;
  ::close(dfd);
  if (!ok) return std::unexpected(fmt::format("{}: fsync of the folder failed: {}", dir, std::strerror(e)));
  return {};
}

std::expected<void, std::string> write_checked_file(const std::string& path, const Magic& magic, uint32_t version,
                                                    const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> header(kHeader);
  const uint64_t n = payload.size();
  const uint32_t crc = static_cast<uint32_t>(crc32_z(0L, payload.data(), payload.size()));
  std::memcpy(header.data(), magic.data(), 8);
  std::memcpy(header.data() + 8, &version, 4);
  std::memcpy(header.data() + 12, &n, 8);
  std::memcpy(header.data() + 20, &crc, 4);

  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return std::unexpected(fmt::format("{}: cannot create: {}", tmp, std::strerror(errno)));
  auto write_all = [&](const uint8_t* p, size_t size) -> int {
    size_t done = 0;
    while (done < size) {
      const ssize_t w = ::write(fd, p + done, size - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) return w < 0 ? errno : ENOSPC;
      done += static_cast<size_t>(w);
    }
    return 0;
  };
  int e = write_all(header.data(), header.size());
  if (!e) e = write_all(payload.data(), payload.size());
  if (e) {
    ::close(fd);
    ::unlink(tmp.c_str());
    return std::unexpected(fmt::format("{}: write failed: {}", tmp, std::strerror(e)));
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_errno = errno;
  if (::close(fd) != 0 || !synced) {
    ::unlink(tmp.c_str());
    return std::unexpected(fmt::format("{}: fsync or close failed: {}", tmp, std::strerror(synced ? errno : sync_errno)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return std::unexpected(fmt::format("{}: rename failed: {}", path, std::strerror(e)));
  }
  // The rename itself is durable only once the folder is.
  return sync_folder(std::filesystem::path(path).parent_path().string());
}

std::expected<std::vector<uint8_t>, std::string> read_checked_file(const std::string& path, const Magic& magic,
                                                                   uint32_t version, const char* what) {
  return read_checked_file(path, magic, version, version, what, nullptr);
}

std::expected<std::vector<uint8_t>, std::string> read_checked_file(const std::string& path, const Magic& magic,
                                                                   uint32_t oldest, uint32_t newest, const char* what,
                                                                   uint32_t* version_read) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::unexpected(fmt::format("{}: cannot open", path));
  std::vector<uint8_t> header(kHeader);
  if (!in.read(reinterpret_cast<char*>(header.data()), kHeader) || std::memcmp(header.data(), magic.data(), 8) != 0)
    return std::unexpected(fmt::format("{}: not a {} file (bad magic)", path, what));
  uint32_t file_version = 0, crc = 0;
  uint64_t n = 0;
  std::memcpy(&file_version, header.data() + 8, 4);
  std::memcpy(&n, header.data() + 12, 8);
  std::memcpy(&crc, header.data() + 20, 4);
  if (file_version < oldest || file_version > newest)
    return std::unexpected(oldest == newest
                               ? fmt::format("{}: format version {}; this build reads version {}", path, file_version, newest)
                               : fmt::format("{}: format version {}; this build reads versions {} to {}", path,
                                             file_version, oldest, newest));
  if (version_read) *version_read = file_version;
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec || size < kHeader || size - kHeader != n)
    return std::unexpected(fmt::format("{}: truncated: the header promises {} bytes, the file has {}", path, n,
                                       ec || size < kHeader ? 0 : size - kHeader));
  std::vector<uint8_t> payload(n);
  if (!in.read(reinterpret_cast<char*>(payload.data()), static_cast<std::streamsize>(n)))
    return std::unexpected(fmt::format("{}: read failed", path));
  const uint32_t actual = static_cast<uint32_t>(crc32_z(0L, payload.data(), payload.size()));
  if (actual != crc) return std::unexpected(fmt::format("{}: corrupt: CRC-32 {:08x}, the header says {:08x}", path, actual, crc));
  return payload;
}

}  // namespace pd::store
