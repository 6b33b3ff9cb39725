#include "core/store/keyframe_store.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/store/binary_codec.h"
#include "core/store/checked_file.h"

namespace pd::store {
namespace {

namespace fs = std::filesystem;
constexpr Magic kKeyframeMagic = {'P', 'D', 'K', 'F', 'R', '\r', '\n', '\x1a'};
constexpr Magic kIndexMagic = {'P', 'D', 'K', 'I', 'D', '\r', '\n', '\x1a'};
constexpr uint32_t kVersion = 1;
constexpr int kMaxSide = 8192;
constexpr const char* kIndexName = "index.pdki";

std::expected<std::vector<uint8_t>, std::string> encode(const StoredKeyframe& k) {
  Writer w;
  w.put(k.id);
  w.put(k.capture_ns);
  w.put(static_cast<int32_t>(k.camera.width));
  w.put(static_cast<int32_t>(k.camera.height));
  for (double v : {k.camera.fx, k.camera.fy, k.camera.cx, k.camera.cy, k.camera.k1, k.camera.k2, k.camera.p1,
                   k.camera.p2, k.camera.k3})
    w.put(v);
  w.put_pose(k.T_world_camera);
  std::vector<uint8_t> png;
  cv::Mat bgr;
  cv::cvtColor(k.rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imencode(".png", bgr, png, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    return std::unexpected(fmt::format("keyframe {}: the image does not encode as PNG", k.id));
  w.put_bytes(png.data(), png.size());
  return w.bytes;
}

#define PD_TRY(var, expr)                                                        \
  auto var##_r = (expr);                                                         \
  if (!var##_r) return std::unexpected(fmt::format("{}: {}", where, var##_r.error())); \
  auto var = *var##_r

std::expected<StoredKeyframe, std::string> decode(const std::vector<uint8_t>& bytes, const std::string& where) {
  Reader r(bytes, 0);
  StoredKeyframe k;
  PD_TRY(id, r.get<uint32_t>("the id"));
  PD_TRY(t, r.get<int64_t>("the capture time"));
  PD_TRY(w, r.get<int32_t>("the image width"));
  PD_TRY(h, r.get<int32_t>("the image height"));
  if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide)
    return std::unexpected(fmt::format("{}: image size {}x{} is not plausible", where, w, h));
  k.id = id;
  k.capture_ns = t;
  k.camera.width = w;
  k.camera.height = h;
  for (double* v : {&k.camera.fx, &k.camera.fy, &k.camera.cx, &k.camera.cy, &k.camera.k1, &k.camera.k2, &k.camera.p1,
                    &k.camera.p2, &k.camera.k3}) {
    PD_TRY(x, r.get<double>("the intrinsics"));
    if (!std::isfinite(x)) return std::unexpected(fmt::format("{}: an intrinsic is not finite", where));
    *v = x;
  }
  PD_TRY(pose, r.get_pose("the pose"));
  k.T_world_camera = pose;
  PD_TRY(png, r.get_bytes("the image"));
  if (!r.done()) return std::unexpected(fmt::format("{}: {} bytes after the image", where, bytes.size() - r.at()));
  const cv::Mat bgr = cv::imdecode(png, cv::IMREAD_COLOR);
  if (bgr.empty() || bgr.cols != w || bgr.rows != h)
    return std::unexpected(fmt::format("{}: the image does not decode to {}x{}", where, w, h));
  cv::cvtColor(bgr, k.rgb, cv::COLOR_BGR2RGB);
  return k;
}

size_t bytes_of(const StoredKeyframe& k) { return k.rgb.total() * k.rgb.elemSize(); }

}  // namespace

std::string KeyframeStore::path_of(uint32_t id) const {
  return (fs::path(config_.dir) / fmt::format("kf-{:08x}.pdkf", id)).string();
}

std::expected<std::unique_ptr<KeyframeStore>, std::string> KeyframeStore::open(KeyframeStoreConfig config) {
  std::error_code ec;
  fs::create_directories(config.dir, ec);
  if (ec) return std::unexpected(fmt::format("{}: cannot create the keyframe folder: {}", config.dir, ec.message()));
  // The folder's own entry must survive a crash too, or so would none of its keyframes.
  if (auto p = fs::path(config.dir).lexically_normal().parent_path(); !p.empty())
    if (auto synced = sync_folder(p.string()); !synced) return std::unexpected(synced.error());
  auto s = std::unique_ptr<KeyframeStore>(new KeyframeStore(config));
  // Leftovers of writes a crash cut short: never reported stored.
  for (const auto& e : fs::directory_iterator(config.dir, ec))
    if (e.path().extension() == ".tmp") fs::remove(e.path(), ec);
  const std::string index = (fs::path(config.dir) / kIndexName).string();
  if (fs::exists(index)) {
    auto bytes = read_checked_file(index, kIndexMagic, kVersion, "PD keyframe index");
    if (!bytes)
      return std::unexpected(bytes.error() +
                             " (nothing was changed; move the index aside to rebuild it from the keyframe files)");
    Reader r(*bytes, 0);
    const std::string where = index;
    PD_TRY(n, r.get_count("keyframes", 4 + 96));
    for (uint32_t i = 0; i < n; ++i) {
      PD_TRY(id, r.get<uint32_t>("an id"));
      PD_TRY(pose, r.get_pose("a pose"));
      if (!s->entries_.emplace(id, Entry{pose, nullptr}).second)
        return std::unexpected(fmt::format("{}: keyframe {} is listed twice", index, id));
      if (!fs::exists(s->path_of(id)))
        return std::unexpected(fmt::format("{}: keyframe {} is listed but {} is missing (nothing was changed)", index,
                                           id, s->path_of(id)));
    }
  }
  // Files the index does not list: a crash came between a keyframe's file and the index.
  // (Listed ones are read when first needed.)
  std::set<std::string> listed;
  for (const auto& [id, entry] : s->entries_) listed.insert(s->path_of(id));
  bool adopted = false;
  for (const auto& e : fs::directory_iterator(config.dir, ec)) {
    if (e.path().extension() != ".pdkf") continue;
    const std::string path = e.path().string();
    if (listed.contains(path)) continue;
    auto bytes = read_checked_file(path, kKeyframeMagic, kVersion, "PD keyframe");
    auto k = bytes ? decode(*bytes, path) : std::unexpected(bytes.error());
    if (k && s->path_of(k->id) == path) {
      if (s->entries_.emplace(k->id, Entry{k->T_world_camera, nullptr}).second) {
        ++s->counters_.adopted;
        adopted = true;
      }
      continue;
    }
    ++s->counters_.unreadable;
    fs::rename(path, path + ".bad", ec);   // kept for whoever looks, out of the way
  }
  if (adopted)
    if (auto w = s->write_index(); !w) return std::unexpected(w.error());
  return s;
}

std::expected<void, std::string> KeyframeStore::write_index() const {
  Writer w;
  w.put(static_cast<uint32_t>(entries_.size()));
  for (const auto& [id, e] : entries_) {
    w.put(id);
    w.put_pose(e.pose);
  }
  return write_checked_file((fs::path(config_.dir) / kIndexName).string(), kIndexMagic, kVersion, w.bytes);
}

std::expected<void, std::string> KeyframeStore::put(const StoredKeyframe& k) {
  if (entries_.contains(k.id))
    return std::unexpected(fmt::format("keyframe store: keyframe {} is already stored (update its pose instead)", k.id));
  if (k.rgb.type() != CV_8UC3 || k.rgb.cols != k.camera.width || k.rgb.rows != k.camera.height)
    return std::unexpected(fmt::format("keyframe store: keyframe {}: image {}x{} (type {}) does not match its {}x{} camera",
                                       k.id, k.rgb.cols, k.rgb.rows, k.rgb.type(), k.camera.width, k.camera.height));
  // What would not read back is refused now, not found out at the next open.
  if (!is_rigid_motion(k.T_world_camera))
    return std::unexpected(fmt::format("keyframe store: keyframe {}: the pose is not a rigid motion", k.id));
  if (k.camera.width > kMaxSide || k.camera.height > kMaxSide)
    return std::unexpected(fmt::format("keyframe store: keyframe {}: {}x{} is larger than {} a side", k.id,
                                       k.camera.width, k.camera.height, kMaxSide));
  for (double v : {k.camera.fx, k.camera.fy, k.camera.cx, k.camera.cy, k.camera.k1, k.camera.k2, k.camera.p1,
                   k.camera.p2, k.camera.k3})
    if (!std::isfinite(v)) return std::unexpected(fmt::format("keyframe store: keyframe {}: an intrinsic is not finite", k.id));
  auto bytes = encode(k);
  if (!bytes) return std::unexpected("keyframe store: " + bytes.error());
  if (auto w = write_checked_file(path_of(k.id), kKeyframeMagic, kVersion, *bytes); !w)
    return std::unexpected("keyframe store: " + w.error());
  entries_[k.id] = Entry{k.T_world_camera, nullptr};
  if (auto w = write_index(); !w) {
    entries_.erase(k.id);   // its file stays: the next open adopts it
    return std::unexpected("keyframe store: " + w.error());
  }
  ++counters_.stored;
  auto held = std::make_shared<StoredKeyframe>(k);
  held->rgb = k.rgb.clone();
  hold(held);
  return {};
}

std::expected<void, std::string> KeyframeStore::update_pose(uint32_t id, const geo::Pose& T) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::unexpected(fmt::format("keyframe store: no keyframe {}", id));
  if (!is_rigid_motion(T))
    return std::unexpected(fmt::format("keyframe store: keyframe {}: the pose is not a rigid motion", id));
  const geo::Pose before = it->second.pose;
  it->second.pose = T;
  if (auto w = write_index(); !w) {
    it->second.pose = before;
    return std::unexpected("keyframe store: " + w.error());
  }
  if (it->second.image) {
    auto moved = std::make_shared<StoredKeyframe>(*it->second.image);   // shares the pixels
    moved->T_world_camera = T;
    it->second.image = moved;
  }
  ++counters_.pose_updates;
  return {};
}

std::expected<std::shared_ptr<const StoredKeyframe>, std::string> KeyframeStore::get(uint32_t id) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::unexpected(fmt::format("keyframe store: no keyframe {}", id));
  if (it->second.image) return it->second.image;
  const std::string path = path_of(id);
  auto bytes = read_checked_file(path, kKeyframeMagic, kVersion, "PD keyframe");
  if (!bytes) return std::unexpected("keyframe store: " + bytes.error());
  auto k = decode(*bytes, path);
  if (!k) return std::unexpected("keyframe store: " + k.error());
  if (k->id != id) return std::unexpected(fmt::format("keyframe store: {} holds keyframe {}, not {}", path, k->id, id));
  k->T_world_camera = it->second.pose;   // the index has the newest
  ++counters_.loads;
  auto held = std::make_shared<const StoredKeyframe>(std::move(*k));
  hold(held);
  return held;
}

void KeyframeStore::hold(const std::shared_ptr<const StoredKeyframe>& k) {
  auto& e = entries_.at(k->id);
  if (e.image) memory_bytes_ -= bytes_of(*e.image);
  e.image = k;
  memory_bytes_ += bytes_of(*k);
  // Over the quota: the farthest from the view go (never the one just held); a keyframe
  // looking the other way counts as far as one a metre off.
  while (memory_bytes_ > config_.main_memory_bytes) {
    uint32_t worst = 0;
    double far = -1;
    for (const auto& [id, entry] : entries_)
      if (entry.image && id != k->id && geo::view_gap(entry.pose, view_) > far) {
        far = geo::view_gap(entry.pose, view_);
        worst = id;
      }
    if (far < 0) break;
    memory_bytes_ -= bytes_of(*entries_.at(worst).image);
    entries_.at(worst).image.reset();
    ++counters_.evictions;
  }
}

std::expected<void, std::string> KeyframeStore::set_aside(uint32_t id, const std::string& suffix) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return std::unexpected(fmt::format("keyframe store: no keyframe {}", id));
  if (suffix.empty() || suffix.find('/') != std::string::npos || suffix == "pdkf" || suffix == "tmp")
    return std::unexpected(fmt::format("keyframe store: '{}' is not a suffix to set a keyframe aside with", suffix));
  const std::string path = path_of(id);
  // The index first: a crash after it leaves the file, which the next open adopts (nothing
  // lost); renamed, it is out of the store for good.
  Entry kept = it->second;
  entries_.erase(it);
  if (auto w = write_index(); !w) {
    entries_.emplace(id, std::move(kept));
    return std::unexpected("keyframe store: " + w.error());
  }
  if (kept.image) memory_bytes_ -= bytes_of(*kept.image);
  std::error_code ec;
  fs::rename(path, path + "." + suffix, ec);
  if (ec) return std::unexpected(fmt::format("keyframe store: {}: cannot rename it to {}.{}: {}", path, path, suffix, ec.message()));
  if (auto synced = sync_folder(config_.dir); !synced) return std::unexpected("keyframe store: " + synced.error());
  ++counters_.set_aside;
  return {};
}

void KeyframeStore::set_view(const geo::Pose& T) { view_ = T; }

std::vector<uint32_t> KeyframeStore::ids() const {
  std::vector<uint32_t> out;
  for (const auto& [id, e] : entries_) out.push_back(id);
  return out;
}

const geo::Pose* KeyframeStore::pose(uint32_t id) const {
  auto it = entries_.find(id);
  return it == entries_.end() ? nullptr : &it->second.pose;
}

std::vector<uint32_t> KeyframeStore::in_memory() const {
  std::vector<uint32_t> out;
  for (const auto& [id, e] : entries_)
    if (e.image) out.push_back(id);
  return out;
}

}  // namespace pd::store
