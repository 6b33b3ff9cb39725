#include "core/recon/map_file.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <set>
#include <tuple>
#include <fstream>
#include <unordered_set>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace pd::recon {
namespace {

// Numbers are written as the machine holds them; every machine this runs on is little-endian.
static_assert(std::endian::native == std::endian::little, "the map format is little-endian");

constexpr char kMagic[8] = {'P', 'D', 'M', 'A', 'P', '\r', '\n', '\x1a'};
constexpr size_t kHeader = 8 + 4 + 8 + 4;
constexpr int kMaxImageSide = 8192;
constexpr size_t kFeatureBytes = 2 * 8 + 2 * 8 + 32 + 4 + 4;

// Width, height, bit depth and colour type from a PNG's IHDR, before anything is decoded
// (a small file can claim a huge image).
struct PngHeader {
  uint32_t width = 0, height = 0;
  uint8_t depth = 0, colour = 0;
};
std::optional<PngHeader> png_header(const std::vector<uint8_t>& b) {
  static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() < 26 || std::memcmp(b.data(), sig, 8) != 0 || std::memcmp(b.data() + 12, "IHDR", 4) != 0)
    return std::nullopt;
  auto be32 = [&](size_t at) {
    return (uint32_t{b[at]} << 24) | (uint32_t{b[at + 1]} << 16) | (uint32_t{b[at + 2]} << 8) | uint32_t{b[at + 3]};
  };
  return PngHeader{be32(16), be32(20), b[24], b[25]};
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
    const geo::Mat3 R = T.linear();
    if ((R * R.transpose() - geo::Mat3::Identity()).norm() > 1e-6 || R.determinant() < 0)
      return std::unexpected(fmt::format("byte {}: {} is not a rotation", at_, what));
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

#define PD_TRY(var, expr)                                              \
  auto var##_r = (expr);                                               \
  if (!var##_r) return std::unexpected(where + var##_r.error());       \
  auto var = *var##_r

std::expected<Map, std::string> parse(const std::vector<uint8_t>& bytes, const std::string& where) {
  Reader r(bytes, kHeader);
  PD_TRY(sequence, r.get<uint64_t>("the event sequence"));
  PD_TRY(nk, r.get_count("keyframes", 8));
  std::vector<Keyframe> keyframes;
  std::unordered_set<KeyframeId> ids;
  for (uint32_t k = 0; k < nk; ++k) {
    auto img = std::make_shared<KeyframeImage>();
    Keyframe kf;
    PD_TRY(id, r.get<uint32_t>("a keyframe id"));
    if (id == 0 || !ids.insert(id).second) return std::unexpected(fmt::format("{}keyframe {}: id {} is zero or repeated", where, k, id));
    img->id = id;
    PD_TRY(t, r.get<int64_t>("a capture time"));
    img->capture_time = TimePoint(std::chrono::nanoseconds(t));
    PD_TRY(w, r.get<int32_t>("the image width"));
    PD_TRY(h, r.get<int32_t>("the image height"));
    if (w <= 0 || h <= 0 || w > kMaxImageSide || h > kMaxImageSide)
      return std::unexpected(fmt::format("{}keyframe {}: image size {}x{} is not plausible", where, id, w, h));
    img->camera.width = w;
    img->camera.height = h;
    double* cam[] = {&img->camera.fx, &img->camera.fy, &img->camera.cx, &img->camera.cy, &img->camera.k1,
                     &img->camera.k2, &img->camera.p1, &img->camera.p2, &img->camera.k3};
    for (double* v : cam) {
      PD_TRY(x, r.get<double>("the intrinsics"));
      if (!std::isfinite(x)) return std::unexpected(fmt::format("{}keyframe {}: intrinsics not finite", where, id));
      *v = x;
    }
    if (img->camera.fx <= 0 || img->camera.fy <= 0)
      return std::unexpected(fmt::format("{}keyframe {}: focal length not positive", where, id));
    PD_TRY(pose, r.get_pose("a keyframe pose"));
    kf.T_world_camera = pose;
    PD_TRY(prior, r.get_pose("a kinematic pose"));
    img->T_world_prior = prior;
    PD_TRY(depth, r.get<double>("a median depth"));
    if (!std::isfinite(depth) || depth < 0)
      return std::unexpected(fmt::format("{}keyframe {}: median depth {} is not a distance", where, id, depth));
    kf.median_depth = depth;
    PD_TRY(nf, r.get_count("features", kFeatureBytes));
    Features& f = img->features;
    f.pixels.resize(nf);
    f.normalized.resize(nf);
    f.descriptors.resize(nf);
    f.octave.resize(nf);
    kf.point_of.resize(nf);
    for (uint32_t i = 0; i < nf; ++i) {
      for (int c = 0; c < 2; ++c) {
        PD_TRY(v, r.get<double>("a feature pixel"));
        if (!(v >= 0 && v < (c == 0 ? w : h)))
          return std::unexpected(fmt::format("{}keyframe {} feature {}: pixel {} is outside the image", where, id, i, v));
        f.pixels[i][c] = v;
      }
      for (int c = 0; c < 2; ++c) {
        PD_TRY(v, r.get<double>("a feature ray"));
        if (!std::isfinite(v)) return std::unexpected(fmt::format("{}keyframe {} feature {}: ray not finite", where, id, i));
        f.normalized[i][c] = v;
      }
      PD_TRY(d, r.get<Descriptor>("a descriptor"));
      f.descriptors[i] = d;
      PD_TRY(o, r.get<int32_t>("an octave"));
      if (o < 0 || o > 31) return std::unexpected(fmt::format("{}keyframe {} feature {}: octave {}", where, id, i, o));
      f.octave[i] = o;
      PD_TRY(p, r.get<uint32_t>("a feature's point"));
      kf.point_of[i] = p;
    }
    PD_TRY(png, r.get_bytes("the keyframe image"));
    const auto ihdr = png_header(png);
    if (!ihdr || ihdr->width != static_cast<uint32_t>(w) || ihdr->height != static_cast<uint32_t>(h) || ihdr->depth != 8 ||
        (ihdr->colour != 0 && ihdr->colour != 2))
      return std::unexpected(fmt::format("{}keyframe {}: the image is not an 8-bit grey or RGB {}x{} PNG", where, id, w, h));
    img->rgb = cv::imdecode(png, cv::IMREAD_UNCHANGED);
    if (img->rgb.empty() || img->rgb.cols != w || img->rgb.rows != h || img->rgb.depth() != CV_8U ||
        (img->rgb.channels() != 1 && img->rgb.channels() != 3))
      return std::unexpected(fmt::format("{}keyframe {}: the image does not decode as {}x{} 8-bit", where, id, w, h));
    if (img->rgb.channels() == 3) {
      cv::cvtColor(img->rgb, img->rgb, cv::COLOR_BGR2RGB);
      cv::cvtColor(img->rgb, img->grey, cv::COLOR_RGB2GRAY);
    } else {
      img->grey = img->rgb;
    }
    kf.image = std::move(img);
    keyframes.push_back(std::move(kf));
  }
  std::unordered_map<KeyframeId, const Keyframe*> by_id;
  for (const auto& k : keyframes) by_id[k.id()] = &k;
  PD_TRY(np, r.get_count("points", 4 + 24 + 32 + 4));
  std::vector<MapPoint> points;
  std::unordered_set<PointId> pids;
  std::set<std::tuple<KeyframeId, int32_t, PointId>> claimed;   // what the points say they are
  for (uint32_t k = 0; k < np; ++k) {
    MapPoint p;
    PD_TRY(id, r.get<uint32_t>("a point id"));
    if (id == 0 || !pids.insert(id).second) return std::unexpected(fmt::format("{}point {}: id {} is zero or repeated", where, k, id));
    p.id = id;
    for (int c = 0; c < 3; ++c) {
      PD_TRY(v, r.get<double>("a point position"));
      if (!std::isfinite(v)) return std::unexpected(fmt::format("{}point {}: position not finite", where, id));
      p.X[c] = v;
    }
    PD_TRY(d, r.get<Descriptor>("a point descriptor"));
    p.descriptor = d;
    PD_TRY(no, r.get_count("observations", 8));
    for (uint32_t j = 0; j < no; ++j) {
      PD_TRY(kid, r.get<uint32_t>("an observation's keyframe"));
      PD_TRY(feature, r.get<int32_t>("an observation's feature"));
      auto it = by_id.find(kid);
      if (it == by_id.end() || feature < 0 || static_cast<size_t>(feature) >= it->second->point_of.size() ||
          it->second->point_of[static_cast<size_t>(feature)] != id)
        return std::unexpected(fmt::format("{}point {}: observation {} names keyframe {} feature {}, which is not it",
                                           where, id, j, kid, feature));
      if (!claimed.emplace(kid, feature, id).second)
        return std::unexpected(fmt::format("{}point {}: observation {} repeats keyframe {} feature {}", where, id, j, kid, feature));
      p.observations.push_back({kid, feature});
    }
    points.push_back(std::move(p));
  }
  if (!r.done()) return std::unexpected(fmt::format("{}{} bytes after the last point", where, bytes.size() - r.at()));
  // Both directions agree: every feature that names a point is one of that point's observations.
  for (const auto& k : keyframes)
    for (size_t i = 0; i < k.point_of.size(); ++i)
      if (const PointId p = k.point_of[i]; p && !claimed.contains({k.id(), static_cast<int32_t>(i), p}))
        return std::unexpected(
            fmt::format("{}keyframe {} feature {} names point {}, which does not list it", where, k.id(), i, p));
  return Map::restore(std::move(keyframes), std::move(points), sequence);
}

}  // namespace

std::expected<void, std::string> write_map(const Map& map, const std::string& path) {
  Writer w;
  w.bytes.resize(kHeader);
  w.put(map.last_sequence());
  w.put(static_cast<uint32_t>(map.keyframes().size()));
  for (const auto& kf : map.keyframes()) {
    const KeyframeImage& img = *kf.image;
    w.put(img.id);
    w.put(static_cast<int64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(img.capture_time.time_since_epoch()).count()));
    w.put(static_cast<int32_t>(img.camera.width));
    w.put(static_cast<int32_t>(img.camera.height));
    for (double v : {img.camera.fx, img.camera.fy, img.camera.cx, img.camera.cy, img.camera.k1, img.camera.k2,
                     img.camera.p1, img.camera.p2, img.camera.k3})
      w.put(v);
    w.put_pose(kf.T_world_camera);
    w.put_pose(img.T_world_prior);
    w.put(kf.median_depth);
    const Features& f = img.features;
    w.put(static_cast<uint32_t>(f.size()));
    for (size_t i = 0; i < f.size(); ++i) {
      w.put(f.pixels[i].x());
      w.put(f.pixels[i].y());
      w.put(f.normalized[i].x());
      w.put(f.normalized[i].y());
      w.put(f.descriptors[i]);
      w.put(static_cast<int32_t>(f.octave[i]));
      w.put(kf.point_of[i]);
    }
    std::vector<uint8_t> png;
    cv::Mat bgr;
    if (img.rgb.channels() == 3)
      cv::cvtColor(img.rgb, bgr, cv::COLOR_RGB2BGR);
    else
      bgr = img.rgb;
    if (!cv::imencode(".png", bgr, png)) return std::unexpected(fmt::format("{}: keyframe {}: PNG encoding failed", path, img.id));
    w.put_bytes(png.data(), png.size());
  }
  w.put(static_cast<uint32_t>(map.points().size()));
  for (const auto& [id, p] : map.points()) {
    w.put(id);
    w.put(p.X.x());
    w.put(p.X.y());
    w.put(p.X.z());
    w.put(p.descriptor);
    w.put(static_cast<uint32_t>(p.observations.size()));
    for (const auto& o : p.observations) {
      w.put(o.keyframe);
      w.put(static_cast<int32_t>(o.feature));
    }
  }
  const uint64_t payload = w.bytes.size() - kHeader;
  const uint32_t crc = static_cast<uint32_t>(crc32_z(0L, w.bytes.data() + kHeader, payload));
  std::memcpy(w.bytes.data(), kMagic, 8);
  std::memcpy(w.bytes.data() + 8, &kMapFormatVersion, 4);
  std::memcpy(w.bytes.data() + 12, &payload, 8);
  std::memcpy(w.bytes.data() + 20, &crc, 4);

  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return std::unexpected(fmt::format("{}: cannot create: {}", tmp, std::strerror(errno)));
  size_t done = 0;
  while (done < w.bytes.size()) {
    const ssize_t n = ::write(fd, w.bytes.data() + done, w.bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      return std::unexpected(fmt::format("{}: write failed: {}", tmp, std::strerror(e)));
    }
    done += static_cast<size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const int sync_errno = errno;
  if (::close(fd) != 0 || !synced) {
    ::unlink(tmp.c_str());
    return std::unexpected(fmt::format("{}: fsync or close failed: {}", tmp, std::strerror(synced ? errno : sync_errno)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return std::unexpected(fmt::format("{}: rename failed: {}", path, std::strerror(errno)));
  }
  // The rename itself is durable only once the folder is.
  const std::string dir = std::filesystem::path(path).parent_path().empty() ? std::string(".")
                                                                             : std::filesystem::path(path).parent_path().string();
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    const bool ok = ::fsync(dfd) == 0;
    ::close(dfd);
    if (!ok) return std::unexpected(fmt::format("{}: fsync of the folder failed: {}", dir, std::strerror(errno)));
  }
  return {};
}

std::expected<Map, std::string> read_map(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::unexpected(fmt::format("{}: cannot open", path));
  const std::string where = path + ": ";
  // The header first: a file that is not a map (or not this version) is not read whole.
  std::vector<uint8_t> bytes(kHeader);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), kHeader) || std::memcmp(bytes.data(), kMagic, 8) != 0)
    return std::unexpected(where + "not a PD map file (bad magic)");
  uint32_t version = 0, crc = 0;
  uint64_t payload = 0;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&payload, bytes.data() + 12, 8);
  std::memcpy(&crc, bytes.data() + 20, 4);
  if (version != kMapFormatVersion)
    return std::unexpected(fmt::format("{}format version {}; this build reads version {}", where, version, kMapFormatVersion));
  std::error_code ec;
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (ec || size - kHeader != payload)
    return std::unexpected(fmt::format("{}truncated: the header promises {} bytes of map, the file has {}", where, payload,
                                       ec ? 0 : size - kHeader));
  bytes.resize(kHeader + payload);
  if (!in.read(reinterpret_cast<char*>(bytes.data() + kHeader), static_cast<std::streamsize>(payload)))
    return std::unexpected(fmt::format("{}read failed", where));
  const uint32_t actual = static_cast<uint32_t>(crc32_z(0L, bytes.data() + kHeader, payload));
  if (actual != crc) return std::unexpected(fmt::format("{}corrupt: CRC-32 {:08x}, the header says {:08x}", where, actual, crc));
  return parse(bytes, where);
}

}  // namespace pd::recon
