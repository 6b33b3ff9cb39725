// Model-based PD's frame rate: the bench mesh (about 5k facets) textured from 8 keyframes
// into a 640x480 view through the lens, read back to main memory, on whatever EGL gives
// (llvmpipe here). Keyframes resident (the steady state), and a new keyframe every frame
// (an upload and a depth pre-pass each); and the structure warp, the newest frame alone.
//   build/bin/model_render_bench [--frames N]
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <numbers>

#include <fmt/format.h>

#include "core/predict/model_renderer.h"
#include "core/render/egl_context.h"
#include "mocks/scene/scene_renderer.h"

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kDeg = std::numbers::pi / 180.0;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
double p99(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[std::min(v.size() - 1, v.size() * 99 / 100)];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pd;
  int frames = 120;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::max(1, std::atoi(argv[++i]));
    else {
      fmt::print(stderr, "model_render_bench: {}: unknown argument (--frames N)\n", argv[i]);
      return 2;
    }
  }
  auto gl = render::EglContext::create_headless();
  if (!gl) {
    fmt::print(stderr, "model_render_bench: {}\n", gl.error());
    return 1;
  }
  const auto scene = mocks::SyntheticScene::workbench();
  const auto camera = geo::CameraIntrinsics::elbow_camera(640, 480);
  auto truth = mocks::SceneRenderer::create(scene, camera);
  auto model = predict::ModelRenderer::create(camera);
  if (!truth || !model) {
    fmt::print(stderr, "model_render_bench: {}\n", !truth ? truth.error() : model.error());
    return 1;
  }
  // The edge that cuts the bench into about 5k facets.
  auto mesh = scene.surface_mesh(0.1);
  for (double edge = 0.1; mesh.triangles.size() < 5000; edge *= 0.95) mesh = scene.surface_mesh(edge);
  if (auto e = (*model)->set_mesh(mesh.vertices, mesh.triangles); !e) return fmt::print(stderr, "{}\n", e.error()), 1;
  auto pose_at = [](double a, double r) {
    const geo::Vec3 target(0.02 * std::cos(a), 0.02 * std::sin(a), 0);
    return geo::look_at(target + geo::rot_z(a) * geo::Vec3(r, -0.12, 0.6), target, {0, -1, 0});
  };
  std::vector<predict::ModelKeyframe> kfs;
  for (int k = 0; k < 16; ++k) {
    predict::ModelKeyframe kf{static_cast<uint32_t>(k + 1), {}, camera, pose_at(k * 22.5 * kDeg, 0.08)};
    if (auto e = (*truth)->render(kf.T_world_camera, kf.rgb); !e) return fmt::print(stderr, "{}\n", e.error()), 1;
    kfs.push_back(std::move(kf));
  }
  std::vector<const predict::ModelKeyframe*> eight;
  for (int k = 0; k < 8; ++k) eight.push_back(&kfs[static_cast<size_t>(k)]);
  cv::Mat view;
  std::vector<double> resident, changing;
  double coverage = 0;
  for (int f = 0; f < frames + 5; ++f) {
    const auto t = Clock::now();
    auto s = (*model)->render(pose_at(f * 0.5 * kDeg, 0.04), eight, view);
    if (!s) return fmt::print(stderr, "{}\n", s.error()), 1;
    if (f >= 5) resident.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    coverage = s->coverage;
  }
  for (int f = 0; f < frames; ++f) {
    // Each frame swaps one keyframe for one not resident: an upload and a depth pre-pass.
    eight[static_cast<size_t>(f % 8)] = &kfs[static_cast<size_t>(8 + (f % 8) + 8 * ((f / 8) % 2 == 0 ? 0 : -1))];
    const auto t = Clock::now();
    auto s = (*model)->render(pose_at(f * 0.5 * kDeg, 0.04), eight, view);
    if (!s) return fmt::print(stderr, "{}\n", s.error()), 1;
    changing.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  for (size_t n : {0u, 1u, 2u, 4u}) {
    std::vector<const predict::ModelKeyframe*> some(eight.begin(), eight.begin() + static_cast<long>(n));
    std::vector<double> ms;
    for (int f = 0; f < std::max(10, frames / 4); ++f) {
      const auto t = Clock::now();
      if (auto s = (*model)->render(pose_at(f * 0.5 * kDeg, 0.04), some, view); !s) return 1;
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    }
    fmt::print("  {} keyframe(s) resident: median {:.2f} ms\n", n, median(ms));
  }
  // Structure warp: the newest frame (new every frame: an upload and a depth pre-pass) through the mesh.
  predict::ModelRenderConfig one;
  one.texture_slots = 1;
  auto structure = predict::ModelRenderer::create(camera, one);
  if (!structure) return fmt::print(stderr, "{}\n", structure.error()), 1;
  if (auto e = (*structure)->set_mesh(mesh.vertices, mesh.triangles); !e) return 1;
  std::vector<double> structure_ms;
  for (int f = 0; f < frames; ++f) {
    predict::ModelKeyframe newest = kfs[static_cast<size_t>(f % 16)];
    newest.id = 1000 + static_cast<uint32_t>(f);
    const auto t = Clock::now();
    if (auto s = (*structure)->render(pose_at(f * 0.5 * kDeg, 0.04), {&newest}, view); !s) return 1;
    structure_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t).count());
  }
  fmt::print("structure warp (newest frame through the mesh), 640x480: median {:.2f} ms ({:.0f} fps), p99 {:.2f} ms\n",
             median(structure_ms), 1000.0 / median(structure_ms), p99(structure_ms));
  fmt::print("model-based view, 640x480, 8 keyframes, {} facets, on {} ({})\n", mesh.triangles.size(),
             (*gl)->renderer(), (*gl)->platform());
  fmt::print("  keyframes resident: median {:.2f} ms ({:.0f} fps), p99 {:.2f} ms, coverage {:.0f}%\n", median(resident),
             1000.0 / median(resident), p99(resident), 100 * coverage);
  fmt::print("  one keyframe new per frame: median {:.2f} ms ({:.0f} fps), p99 {:.2f} ms\n", median(changing),
             1000.0 / median(changing), p99(changing));
  return 0;
}
