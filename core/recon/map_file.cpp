#include "core/recon/map_file.h"

#include <cstring>
#include <set>
#include <tuple>
#include <unordered_set>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/store/binary_codec.h"
#include "core/store/checked_file.h"

namespace pd::recon {
namespace {

using store::Reader;
using store::Writer;
constexpr store::Magic kMagic = {'P', 'D', 'M', 'A', 'P', '\r', '\n', '\x1a'};
constexpr int kMaxImageSide = 8192;
// Ids a map file may hold: below 2^31, so that the ids the map goes on to give out after
// loading (next = largest + 1, uint32_t) cannot wrap round to 0, the "no point" id, for
// another 2^31 keyframes or points (years of mapping). A larger id comes from a damaged file.
constexpr uint32_t kMaxId = 0x7FFFFFFFu;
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

#define PD_TRY(var, expr)                                              \
  auto var##_r = (expr);                                               \
  if (!var##_r) return std::unexpected(where + var##_r.error());       \
  auto var = *var##_r

// An image's bytes check against the size the file gives it before they are decoded.
std::expected<void, std::string> set_image(KeyframeImage& img, cv::Mat decoded, int w, int h) {
  if (decoded.empty() || decoded.cols != w || decoded.rows != h || decoded.depth() != CV_8U ||
      (decoded.channels() != 1 && decoded.channels() != 3))
    return std::unexpected(fmt::format("the image does not decode as {}x{} 8-bit", w, h));
  img.rgb = std::move(decoded);
  if (img.rgb.channels() == 3)
    cv::cvtColor(img.rgb, img.grey, cv::COLOR_RGB2GRAY);
  else
    img.grey = img.rgb;
  return {};
}

constexpr uint8_t kImagesEmbedded = 1, kImagesInStore = 0;

std::expected<Map, std::string> parse(const std::vector<uint8_t>& bytes, uint32_t version, const KeyframeImages* source,
                                      const std::string& where) {
  Reader r(bytes, 0);
  uint8_t images = kImagesEmbedded;
  if (version >= 2) {
    PD_TRY(where_images, r.get<uint8_t>("where the images are"));
    if (where_images != kImagesEmbedded && where_images != kImagesInStore)
      return std::unexpected(fmt::format("{}image placement {} is neither 0 (a keyframe store) nor 1 (in the file)",
                                         where, where_images));
    if (where_images == kImagesInStore && (!source || !source->fetch))
      return std::unexpected(fmt::format("{}its keyframe images are in a keyframe store, and none was given", where));
    images = where_images;
  }
  PD_TRY(sequence, r.get<uint64_t>("the event sequence"));
  PD_TRY(nk, r.get_count("keyframes", 8));
  std::vector<Keyframe> keyframes;
  std::unordered_set<KeyframeId> ids;
  for (uint32_t k = 0; k < nk; ++k) {
    auto img = std::make_shared<KeyframeImage>();
    Keyframe kf;
    PD_TRY(id, r.get<uint32_t>("a keyframe id"));
    if (id == 0 || !ids.insert(id).second) return std::unexpected(fmt::format("{}keyframe {}: id {} is zero or repeated", where, k, id));
    if (id > kMaxId) return std::unexpected(fmt::format("{}keyframe {}: id {} is beyond the ids a map gives out (2^31)", where, k, id));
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
    if (images == kImagesEmbedded) {
      PD_TRY(png, r.get_bytes("the keyframe image"));
      const auto ihdr = png_header(png);
      if (!ihdr || ihdr->width != static_cast<uint32_t>(w) || ihdr->height != static_cast<uint32_t>(h) ||
          ihdr->depth != 8 || (ihdr->colour != 0 && ihdr->colour != 2))
        return std::unexpected(fmt::format("{}keyframe {}: the image is not an 8-bit grey or RGB {}x{} PNG", where, id, w, h));
      cv::Mat decoded = cv::imdecode(png, cv::IMREAD_UNCHANGED);
      if (!decoded.empty() && decoded.channels() == 3) cv::cvtColor(decoded, decoded, cv::COLOR_BGR2RGB);
      if (auto set = set_image(*img, std::move(decoded), w, h); !set)
        return std::unexpected(fmt::format("{}keyframe {}: {}", where, id, set.error()));
    } else {
      auto fetched = source->fetch(id);
      if (!fetched) return std::unexpected(fmt::format("{}keyframe {}: {}", where, id, fetched.error()));
      if (auto set = set_image(*img, std::move(*fetched), w, h); !set)
        return std::unexpected(fmt::format("{}keyframe {}: the store's image: {}", where, id, set.error()));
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
    if (id > kMaxId) return std::unexpected(fmt::format("{}point {}: id {} is beyond the ids a map gives out (2^31)", where, k, id));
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

std::expected<void, std::string> write_map(const Map& map, const std::string& path, const KeyframeImages* images) {
  Writer w;
  w.put(images ? kImagesInStore : kImagesEmbedded);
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
    if (images) {
      if (!images->keep) return std::unexpected(fmt::format("{}: no keyframe store to keep the images in", path));
      if (auto kept = images->keep(kf); !kept)
        return std::unexpected(fmt::format("{}: keyframe {}: {} (the file was not written)", path, img.id, kept.error()));
      continue;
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
  return store::write_checked_file(path, kMagic, kMapFormatVersion, w.bytes);
}

std::expected<Map, std::string> read_map(const std::string& path, const KeyframeImages* images) {
  uint32_t version = 0;
  const auto bytes = store::read_checked_file(path, kMagic, 1, kMapFormatVersion, "PD map", &version);
  if (!bytes) return std::unexpected(bytes.error());
  return parse(*bytes, version, images, path + ": ");
}

}  // namespace pd::recon
