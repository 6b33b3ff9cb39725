#pragma once
// What the file-reading fuzz targets share: a scratch folder of their own (in /dev/shm when
// there is one: tmpfs, so the fsyncs of the durable writers cost nothing), whole files in and
// out, a property check that says which property broke, and seed writing: run with
// PD_FUZZ_SEEDS=DIR, a target writes its seeds there (made by the project's own writers, so
// they follow any format change) and exits instead of fuzzing.
#include <unistd.h>
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

namespace pd::fuzz {

// Aborts (a finding) with the property that broke.
#define PD_FUZZ_CHECK(cond, what)                                              \
  do {                                                                         \
    if (!(cond)) {                                                             \
      std::fprintf(stderr, "PROPERTY BROKEN: %s (%s:%d: %s)\n", what, __FILE__, \
                   __LINE__, #cond);                                           \
      std::abort();                                                            \
    }                                                                          \
  } while (0)

inline std::filesystem::path& scratch_root() {
  static std::filesystem::path root;
  return root;
}

inline void remove_scratch() {
  std::error_code ec;
  if (!scratch_root().empty()) std::filesystem::remove_all(scratch_root(), ec);
}

// A folder for this process, removed when it exits normally.
inline const std::filesystem::path& scratch() {
  auto& root = scratch_root();
  if (root.empty()) {
    std::error_code ec;
    const std::filesystem::path shm = "/dev/shm";
    const auto base = std::filesystem::is_directory(shm, ec) && ::access("/dev/shm", W_OK) == 0
                          ? shm
                          : std::filesystem::temp_directory_path();
    // Those of processes gone (a finding aborts before it can remove its own).
    for (const auto& e : std::filesystem::directory_iterator(base, ec)) {
      const std::string name = e.path().filename().string();
      if (name.starts_with("pd-fuzz-") && !std::filesystem::exists("/proc/" + name.substr(8)))
        std::filesystem::remove_all(e.path(), ec);
    }
    root = base / ("pd-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(root, ec);
    std::filesystem::create_directories(root);
    std::atexit(remove_scratch);
  }
  return root;
}

inline void write_bytes(const std::filesystem::path& p, const void* data, size_t n) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", p.c_str());
    std::abort();
  }
}
inline void write_bytes(const std::filesystem::path& p, const std::vector<uint8_t>& b) { write_bytes(p, b.data(), b.size()); }
inline void write_bytes(const std::filesystem::path& p, const std::string& b) { write_bytes(p, b.data(), b.size()); }

inline std::vector<uint8_t> read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The project's checked files (core/store/checked_file.h): magic 8, version 4, payload length
// 8, CRC-32 4, payload. Sets the length and the CRC to the payload's own, so that a fuzzed
// payload reaches the parser behind the check (the magic and version stay as fuzzed).
inline void fix_checked_header(std::vector<uint8_t>& file) {
  constexpr size_t kHeader = 8 + 4 + 8 + 4;
  if (file.size() < kHeader) return;
  const uint64_t n = file.size() - kHeader;
  const uint32_t crc = static_cast<uint32_t>(crc32_z(0L, file.data() + kHeader, n));
  std::memcpy(file.data() + 12, &n, 8);
  std::memcpy(file.data() + 20, &crc, 4);
}

// The seed folder when the target runs as a seed writer, else null.
inline const char* seed_dir() { return std::getenv("PD_FUZZ_SEEDS"); }
inline void write_seed(const std::string& name, const std::vector<uint8_t>& bytes) {
  std::filesystem::create_directories(seed_dir());
  write_bytes(std::filesystem::path(seed_dir()) / name, bytes);
}
inline void write_seed(const std::string& name, const std::string& bytes) {
  write_seed(name, std::vector<uint8_t>(bytes.begin(), bytes.end()));
}

}  // namespace pd::fuzz
