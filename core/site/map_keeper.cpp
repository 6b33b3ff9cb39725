#include "core/site/map_keeper.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace pd::site {

namespace fs = std::filesystem;

std::expected<void, std::string> check_map_path(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(fs::status(path, ec))) {
    std::string folder = path;
    while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
    return std::unexpected(fmt::format("{}: is a folder: give the map's file, e.g. {}/remote.map", path, folder));
  }
  const fs::path folder = fs::absolute(path, ec).parent_path();
  const auto folder_status = fs::status(folder, ec);
  if (!fs::exists(folder_status))
    return std::unexpected(fmt::format("{}: the folder {} does not exist (create it first)", path, folder.string()));
  if (!fs::is_directory(folder_status))
    return std::unexpected(fmt::format("{}: {} is a file, not a folder", path, folder.string()));
  if (::access(folder.c_str(), W_OK | X_OK) != 0)
    return std::unexpected(fmt::format("{}: the folder {} is not writable (each save writes {}.tmp there)", path,
                                       folder.string(), fs::path(path).filename().string()));
  return {};
}

std::expected<void, std::string> MapKeeperConfig::Check() const {
  if (map_path.empty()) return std::unexpected("no map file given");
  if (auto r = check_map_path(map_path); !r) return r;
  if (!(save_every_s > 0)) return std::unexpected(fmt::format("save_every_s {} is not positive", save_every_s));
  const std::string dir = keyframes();
  std::error_code ec;
  const auto st = fs::status(dir, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) return std::unexpected(fmt::format("{}: the keyframe store is a file, not a folder", dir));
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
      return std::unexpected(fmt::format("{}: the keyframe folder is not writable", dir));
  } else {
    const fs::path parent = fs::absolute(dir, ec).parent_path();
    if (!fs::is_directory(fs::status(parent, ec)))
      return std::unexpected(fmt::format("{}: the keyframe folder's folder {} does not exist", dir, parent.string()));
    if (::access(parent.c_str(), W_OK | X_OK) != 0)
      return std::unexpected(fmt::format("{}: cannot create the keyframe folder in {} (not writable)", dir, parent.string()));
  }
  return {};
}

std::expected<std::unique_ptr<MapKeeper>, std::string> MapKeeper::open(MapKeeperConfig config, RemoteModel& model) {
  if (auto c = config.Check(); !c) return std::unexpected(c.error());
  store::KeyframeStoreConfig sc;
  sc.dir = config.keyframes();
  sc.main_memory_bytes = config.keyframe_memory_bytes;
  auto s = store::KeyframeStore::open(sc);
  if (!s) return std::unexpected(s.error());
  return std::unique_ptr<MapKeeper>(new MapKeeper(std::move(config), model, std::move(*s)));
}

MapKeeper::MapKeeper(MapKeeperConfig c, RemoteModel& m, std::unique_ptr<store::KeyframeStore> s)
    : config_(std::move(c)), model_(m), store_(std::move(s)) {
  images_.keep = [this](const recon::Keyframe& kf) -> std::expected<void, std::string> {
    std::lock_guard lock(store_mutex_);
    if (store_->pose(kf.id())) return {};
    const recon::KeyframeImage& img = *kf.image;
    store::StoredKeyframe k;
    k.id = img.id;
    k.capture_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(img.capture_time.time_since_epoch()).count();
    k.camera = img.camera;
    k.T_world_camera = kf.T_world_camera;
    if (img.rgb.channels() == 1)
      cv::cvtColor(img.rgb, k.rgb, cv::COLOR_GRAY2RGB);
    else
      k.rgb = img.rgb;
    // The newest keyframes stay decoded: the store evicts those farthest from this view.
    store_->set_view(kf.T_world_camera);
    if (auto r = store_->put(k); !r) return r;
    stored_now_.push_back(k.id);
    return {};
  };
  images_.fetch = [this](recon::KeyframeId id) -> std::expected<cv::Mat, std::string> {
    std::lock_guard lock(store_mutex_);
    auto k = store_->get(id);
    if (!k) return std::unexpected(k.error());
    return (*k)->rgb;   // shares the pixels with the store's copy
  };
  model_.set_image_source(images_.fetch);
}

MapKeeper::~MapKeeper() { model_.set_image_source(nullptr); }

size_t MapKeeper::image_memory_bytes() const {
  std::lock_guard lock(store_mutex_);
  return store_->memory_bytes();
}

void MapKeeper::drop_stored_pixels(const recon::MapSnapshot& snap) {
  std::vector<recon::KeyframeId> ids;
  {
    std::lock_guard lock(store_mutex_);
    for (const auto& k : snap.keyframes)
      if (!k.image->rgb.empty() && store_->pose(k.id())) ids.push_back(k.id());
  }
  if (!ids.empty()) counters_.pixels_dropped += model_.reconstruction().drop_pixels(ids);
}

size_t MapKeeper::stored_keyframes() const {
  std::lock_guard lock(store_mutex_);
  return store_->ids().size();
}

std::expected<bool, std::string> MapKeeper::load() {
  std::error_code ec;
  const bool have_map = fs::exists(config_.map_path, ec);
  std::vector<uint32_t> in_store;
  {
    std::lock_guard lock(store_mutex_);
    in_store = store_->ids();
  }
  if (!have_map) {
    // Keyframes with no map that names them belong to some other map: the new map's ids
    // would collide with theirs.
    if (!in_store.empty())
      return std::unexpected(fmt::format(
          "{} holds {} keyframes but {} does not exist: they belong to another map (move the folder aside, or give "
          "the map that goes with it)",
          config_.keyframes(), in_store.size(), config_.map_path));
    // The (empty) map file first: from now on the store's keyframes always have the file that
    // pairs them with this map, even when a crash comes before the first keyframe's save.
    if (auto r = model_.save(config_.map_path, &images_); !r) return std::unexpected(r.error());
    saved_version_ = model_.reconstruction().snapshot()->version;
    return false;
  }
  size_t fetched = 0;
  recon::KeyframeImages counting = images_;
  counting.fetch = [&](recon::KeyframeId id) {
    ++fetched;
    return images_.fetch(id);
  };
  if (auto r = model_.load(config_.map_path, &counting); !r) return std::unexpected(r.error());
  const auto snap = model_.reconstruction().snapshot();
  // What the store holds beyond the map's keyframes was stored by a save whose map file a
  // crash cut short (never reported stored), or, for a map file that holds its own images,
  // is not this map's: set aside (renamed, not deleted), so that no later keyframe with the
  // same id is taken for it.
  std::set<uint32_t> named;
  if (fetched > 0)
    for (const auto& k : snap->keyframes) named.insert(k.id());
  for (uint32_t id : in_store)
    if (!named.contains(id)) {
      std::lock_guard lock(store_mutex_);
      if (auto r = store_->set_aside(id, "orphan"); !r) return std::unexpected(r.error());
    }
  saved_version_ = fetched > 0 || snap->keyframes.empty() ? snap->version : UINT64_MAX;   // images inside: moved at the next save
  if (fetched > 0) drop_stored_pixels(*snap);   // each one read (and checked) above; the store holds them
  return true;
}

std::expected<KeeperSave, std::string> MapKeeper::save() {
  const auto before = model_.reconstruction().snapshot();
  {
    std::lock_guard lock(store_mutex_);
    stored_now_.clear();
  }
  auto r = model_.save(config_.map_path, &images_);
  KeeperSave out;
  {
    std::lock_guard lock(store_mutex_);
    // Stored by this save or by an earlier one whose map file was not written: reported once
    // the file that names them is on disk.
    unreported_.insert(stored_now_.begin(), stored_now_.end());
    if (r) {
      out.stored.assign(unreported_.begin(), unreported_.end());
      unreported_.clear();
    }
  }
  if (!r) {
    ++counters_.save_failures;
    counters_.last_error = r.error();
    return std::unexpected(r.error());
  }
  saved_version_ = before->version;
  // Durable now, in the store and in the file that names them: the map needs their pixels no
  // more (bundle adjustment and tracking use features and poses).
  drop_stored_pixels(*before);
  ++counters_.saves;
  counters_.keyframes_stored += out.stored.size();
  out.keyframes = before->keyframes.size();
  out.points = before->points.size();
  return out;
}

bool MapKeeper::has_new_keyframes(const recon::MapSnapshot& snap) const {
  std::lock_guard lock(store_mutex_);
  return !unreported_.empty() || std::any_of(snap.keyframes.begin(), snap.keyframes.end(), [&](const recon::Keyframe& k) {
           return store_->pose(k.id()) == nullptr;
         });
}

std::optional<std::expected<KeeperSave, std::string>> MapKeeper::tick(std::chrono::steady_clock::time_point now) {
  const auto snap = model_.reconstruction().snapshot();
  const bool fresh = has_new_keyframes(*snap);
  const bool due = snap->version != saved_version_ &&
                   now - last_save_ >= std::chrono::duration<double>(config_.save_every_s);
  const bool retry_wait = last_failed_ && now - last_save_ < std::chrono::duration<double>(config_.save_every_s);
  if ((!fresh && !due) || retry_wait) return std::nullopt;
  last_save_ = now;
  auto r = save();
  last_failed_ = !r;
  return r;
}

std::expected<KeeperSave, std::string> MapKeeper::finish() {
  const auto snap = model_.reconstruction().snapshot();
  if (!has_new_keyframes(*snap) && snap->version == saved_version_)
    return KeeperSave{{}, snap->keyframes.size(), snap->points.size(), false};
  return save();
}

}  // namespace pd::site
