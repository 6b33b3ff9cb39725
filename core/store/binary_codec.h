#pragma once
// Little helpers for the project's binary files: numbers as the machine holds them (every
// machine this runs on is little-endian), length-prefixed byte strings and rigid poses, and
// a reader that names the byte and the field where a file runs short or holds nonsense.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <expected>
#include <string>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

#include "core/geometry/pose.h"

namespace pd::store {

static_assert(std::endian::native == std::endian::little, "the project's files are little-endian");

// What every reader of a pose accepts: finite, a proper rotation (to 1e-6) and a translation.
inline bool is_rigid_motion(const geo::Pose& T) {
  const geo::Mat3 R = T.linear();
  return T.matrix().allFinite() && (R * R.transpose() - geo::Mat3::Identity()).norm() <= 1e-6 && R.determinant() > 0;
}

class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void put_bytes(const uint8_t* p, size_t n) {
    put(static_cast<uint64_t>(n));
    bytes.insert(bytes.end(), p, p + n);
  }
  void put_pose(const geo::Pose& T) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) put(T.matrix()(r, c));
  }
  std::vector<uint8_t> bytes;
};

class Reader {
 public:
  Reader(const std::vector<uint8_t>& b, size_t at) : b_(b), at_(at) {}
  template <typename T>
  std::expected<T, std::string> get(const char* what) {
    if (b_.size() - at_ < sizeof(T))
      return std::unexpected(fmt::format("truncated at byte {} (reading {})", at_, what));
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::expected<std::vector<uint8_t>, std::string> get_bytes(const char* what) {
    auto n = get<uint64_t>(what);
    if (!n) return std::unexpected(n.error());
    if (*n > b_.size() - at_) return std::unexpected(fmt::format("byte {}: {} of {} bytes runs past the end", at_, what, *n));
    std::vector<uint8_t> out(b_.begin() + static_cast<long>(at_), b_.begin() + static_cast<long>(at_ + *n));
    at_ += *n;
    return out;
  }
  std::expected<geo::Pose, std::string> get_pose(const char* what) {
    geo::Pose T = geo::Pose::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        auto v = get<double>(what);
        if (!v) return std::unexpected(v.error());
        if (!std::isfinite(*v)) return std::unexpected(fmt::format("byte {}: {} is not finite", at_ - 8, what));
        T.matrix()(r, c) = *v;
      }
    if (!is_rigid_motion(T)) return std::unexpected(fmt::format("byte {}: {} is not a rotation", at_, what));
    return T;
  }
  // A count that must fit in what is left, `min_each` bytes per item.
  std::expected<uint32_t, std::string> get_count(const char* what, size_t min_each) {
    auto n = get<uint32_t>(what);
    if (!n) return std::unexpected(n.error());
    if (static_cast<uint64_t>(*n) * min_each > b_.size() - at_)
      return std::unexpected(fmt::format("byte {}: {} {} cannot fit in the {} bytes left", at_ - 4, *n, what, b_.size() - at_));
    return *n;
  }
  size_t at() const { return at_; }
  bool done() const { return at_ == b_.size(); }

 private:
  const std::vector<uint8_t>& b_;
  size_t at_;
};

}  // namespace pd::store
