#pragma once
// Model-based prediction on the GPU (paper, sections II.3 and IV): the surface mesh rendered
// from the desired pose, textured by projecting keyframes' raw images onto it.
// - Each keyframe's lens distortion is applied in the fragment shader: raw (distorted)
//   images are projected, with no CPU undistortion pass.
// - A depth pre-pass from each keyframe keeps surfaces it could not see from taking its
//   texture.
// - Keyframes are blended with smooth per-pixel weights, unstructured-lumigraph style: the
//   angle between the desired and the keyframe's ray, the keyframe's sampling resolution,
//   and the distance to its image border.
// - Keyframe images live in a fixed number of texture slots (texture memory's quota): one
//   missing from the slots replaces the keyframe farthest from the view that it does not need.
// The output is what the display camera would capture (its own lens applied), with a
// coverage mask of the pixels some keyframe textured. Needs a current GL context.
#include <array>
#include <cstdint>
#include <expected>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "core/geometry/camera_model.h"
#include "core/geometry/pose.h"

namespace pd::predict {

struct ModelKeyframe {
  uint32_t id = 0;
  cv::Mat rgb;                        // as captured (distorted), CV_8UC3
  geo::CameraIntrinsics intrinsics;
  geo::Pose T_world_camera;
};

struct ModelRenderConfig {
  int texture_slots = 8;              // keyframe images held in texture memory (a view blends at most 8)
  int shadow_size = 512;              // each keyframe's depth pre-pass, pixels square
  double angle_sigma_rad = 0.05;      // blend weight falls off with the angle between rays
  double border_px = 12.0;            // and towards a keyframe's image border
  double near_m = 0.02, far_m = 5.0;
  bool visibility = true;             // the depth pre-pass test (off only to measure what it is worth)
};

struct ModelRenderStats {
  int keyframes = 0;                  // blended in this view
  int uploads = 0;                    // keyframe images sent to texture memory for it
  int depth_passes = 0;               // keyframe depth pre-passes redone for it
  double coverage = 0.0;              // share of the view textured
};

class ModelRenderer {
 public:
  static std::expected<std::unique_ptr<ModelRenderer>, std::string> create(const geo::CameraIntrinsics& display,
                                                                           ModelRenderConfig config = {});
  ~ModelRenderer();
  ModelRenderer(const ModelRenderer&) = delete;
  ModelRenderer& operator=(const ModelRenderer&) = delete;

  // The surface, world frame, replaced whole; every keyframe's depth pre-pass is redone.
  // Fails, keeping the old mesh, for an index out of range.
  std::expected<void, std::string> set_mesh(const std::vector<Eigen::Vector3f>& vertices,
                                            const std::vector<std::array<uint32_t, 3>>& triangles);
  // The view from T_world_desired, textured from `keyframes` (at most texture_slots; all
  // of one image size). Fails naming the keyframe that does not fit.
  std::expected<ModelRenderStats, std::string> render(const geo::Pose& T_world_desired,
                                                      const std::vector<const ModelKeyframe*>& keyframes,
                                                      cv::Mat& out_rgb, cv::Mat* coverage = nullptr);
  const geo::CameraIntrinsics& display() const;
  // Ids of the keyframes now in texture memory.
  std::vector<uint32_t> resident() const;

 private:
  struct Impl;
  explicit ModelRenderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pd::predict
