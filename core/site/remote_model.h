#pragma once
// The remote site's model: the online reconstruction on every camera frame and the carving
// that follows its map, with the result in the form the link's publisher sends. A map saved
// to disk comes back on restart, keyframes and all, and the carving is rebuilt from it.
// process() and content() run on the camera's thread; the mapping runs on its own.
#include <expected>
#include <memory>
#include <optional>
#include <string>

#include "core/carve/map_follower.h"
#include "core/recon/reconstruction.h"
#include "core/site/model_sync.h"

namespace pd::site {

struct RemoteModelConfig {
  recon::ReconConfig recon;
  // The bench and the space the camera moves in; a point outside is refused by the carver.
  carve::WorkingVolume volume{{-0.9, -0.8, -0.2}, {0.9, 0.8, 1.3}, 0.5};
};

class RemoteModel {
 public:
  explicit RemoteModel(RemoteModelConfig config);
  // One frame (RGB or grey) with the arm's idea of the camera pose at its capture; the
  // carving then takes the map's changes. Returns the tracking's result.
  recon::TrackResult process(const cv::Mat& image, TimePoint capture_time, const geo::Pose& T_world_prior);
  // Takes the map's changes now (the mapper works on its own thread, between frames).
  // Returns the milliseconds spent carving, when there was anything to carve.
  std::optional<double> follow();
  // The model as it stands; the same object until the map or the mesh changes.
  std::shared_ptr<const ModelContent> content();

  // A map written earlier (its keyframes, their images and the points): replaces the model.
  // With `images`, the keyframes' images are in a keyframe store (see recon::KeyframeImages).
  std::expected<void, std::string> load(const std::string& path, const recon::KeyframeImages* images = nullptr);
  std::expected<void, std::string> save(const std::string& path, const recon::KeyframeImages* images = nullptr) const {
    return recon_.save(path, images);
  }

  // Where the pixels of keyframes the map has dropped are read (the keyframe store; set by
  // MapKeeper before the threads start): content() hands it to the publisher.
  void set_image_source(std::function<std::expected<cv::Mat, std::string>(uint32_t id)> source) {
    image_source_ = std::move(source);
  }

  recon::Reconstruction& reconstruction() { return recon_; }
  const carve::MapFollower& carving() const { return carving_; }

 private:
  recon::Reconstruction recon_;
  carve::MapFollower carving_;
  std::shared_ptr<const ModelContent> content_;
  std::function<std::expected<cv::Mat, std::string>(uint32_t id)> image_source_;
  uint64_t map_version_ = UINT64_MAX, mesh_version_ = UINT64_MAX, content_version_ = 0;
  uint64_t pixels_dropped_ = 0;
};

}  // namespace pd::site
