#pragma once
// The remote site's map on disk, in the paper's durable tier: every keyframe's image in a
// keyframe store (core/store: written once, fsynced, reloaded at start), and the map file
// (points, the keyframes' geometry and features) naming them by id (recon::map_file v2).
//
// A new keyframe is written as soon as the mapper has taken it (it is then certain and novel:
// the keyframe policy chose it, the mapper kept it), with the map file that names it; only
// then is it reported stored, so a kill -9 at any moment loses no keyframe reported stored:
// the next start loads the map and has it back. Between new keyframes the map file (the
// points that bundle adjustment moves) is rewritten when it changed, every `save_every`.
//
// Main memory: once a keyframe is durable (in the store, and in a map file that names it) the
// map drops its pixels (recon::Map::drop_pixels); the store's decoded images, at most
// `keyframe_memory_bytes` of them (those nearest the newest keyframe), are then the only ones
// in memory, and the publisher reads a keyframe it has not sent from the store (RemoteModel's
// image source). So the remote's memory grows with a keyframe's features and pose, not its
// image.
//
// One thread drives it (tick / finish); load runs before that thread starts.
#include <chrono>
#include <cstdint>
#include <expected>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/recon/map_file.h"
#include "core/site/remote_model.h"
#include "core/store/keyframe_store.h"

namespace pd::site {

struct MapKeeperConfig {
  std::string map_path;
  std::string keyframe_dir;              // default: map_path + ".keyframes"
  double save_every_s = 5;               // a changed map with no new keyframe
  size_t keyframe_memory_bytes = 64ull << 20;   // decoded keyframe images held in main memory
  // Checks the map's path and the keyframe folder (see check_paths).
  std::expected<void, std::string> Check() const;
  std::string keyframes() const { return keyframe_dir.empty() ? map_path + ".keyframes" : keyframe_dir; }
};

// What one save did.
struct KeeperSave {
  std::vector<uint32_t> stored;   // keyframes new in the store, durable now with the file naming them
  size_t keyframes = 0, points = 0;
  bool written = true;            // false: nothing had changed, nothing was written
};

struct MapKeeperCounters {
  uint64_t saves = 0, save_failures = 0, keyframes_stored = 0;
  uint64_t pixels_dropped = 0;   // keyframes whose pixels the map let go, durable in the store
  std::string last_error;
};

class MapKeeper {
 public:
  // Opens (creating) the keyframe store; fails naming the folder or the corrupt index.
  static std::expected<std::unique_ptr<MapKeeper>, std::string> open(MapKeeperConfig config, RemoteModel& model);

  // The map file, when there is one, into the model (its images from the store). A version 1
  // file (images inside) loads too; the next save moves its images to the store.
  // Returns false when there was no file yet: an empty one is written then, before any
  // keyframe goes to the store.
  std::expected<bool, std::string> load();
  ~MapKeeper();   // the model's image source goes with it

  // Saves when there are new keyframes, or the map changed and `save_every` has passed.
  // nullopt: nothing to save. A failed save changes nothing on disk and is retried next time.
  std::optional<std::expected<KeeperSave, std::string>> tick(std::chrono::steady_clock::time_point now);
  // The last save (at exit, after the mapper is idle): whatever changed, however recently the
  // last save was.
  std::expected<KeeperSave, std::string> finish();

  const MapKeeperCounters& counters() const { return counters_; }
  const MapKeeperConfig& config() const { return config_; }
  size_t stored_keyframes() const;
  size_t image_memory_bytes() const;   // the store's decoded images now

 private:
  MapKeeper(MapKeeperConfig c, RemoteModel& m, std::unique_ptr<store::KeyframeStore> s);
  std::expected<KeeperSave, std::string> save();
  bool has_new_keyframes(const recon::MapSnapshot& snap) const;
  // The pixels of the snapshot's keyframes that are in the store, dropped from the map.
  void drop_stored_pixels(const recon::MapSnapshot& snap);
  MapKeeperConfig config_;
  RemoteModel& model_;
  mutable std::mutex store_mutex_;   // keep/fetch run inside the reconstruction's save/load
  std::unique_ptr<store::KeyframeStore> store_;
  recon::KeyframeImages images_;
  std::vector<uint32_t> stored_now_;   // by the save in progress
  std::set<uint32_t> unreported_;      // in the store, the map file naming them not written yet
  bool last_failed_ = false;           // then retried only after save_every
  uint64_t saved_version_ = UINT64_MAX;
  std::chrono::steady_clock::time_point last_save_{};
  MapKeeperCounters counters_;
};

// The map must go where --map says, found out at the start rather than at the first save
// seconds later: a file, not a folder, in a folder that exists and takes new files (each save
// writes FILE.tmp beside it, then renames it over FILE).
std::expected<void, std::string> check_map_path(const std::string& path);

}  // namespace pd::site
