#include "console/sim/rig_sim.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "console/sim/kinematic_noise.h"
#include "console/sim/mock_operator_rig.h"
#include "console/sim/mock_remote_rig.h"
#include "console/sim/view_scoring.h"
#include "console/sim/recon_evaluation.h"
#include "console/sim/scripted_operator.h"
#include "firmware_iface/candump.h"
#include "console/sim/standard_motion.h"
#include "core/geometry/arm_kinematics.h"
#include "core/predict/image_quality.h"
#include "core/predict/keyframe_ranking.h"
#include "core/predict/mode_selector.h"
#include "core/predict/model_renderer.h"
#include "core/predict/point_surface.h"
#include "core/predict/predictor.h"
#include "core/carve/map_follower.h"
#include "core/recon/reconstruction.h"
#include "core/render/egl_context.h"
#include "core/site/operator_site.h"
#include "core/link/sim_link.h"
#include "core/site/remote_site.h"
#include "drivers/camera/camera_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "drivers/wam/wam_driver.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/phantom/sim_phantom_bridge.h"
#include "mocks/wam/sim_arm.h"

namespace pd::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Ground truth | delayed | plane over structure | model | shown; a mode that could not
// render this frame is a black tile.
cv::Mat side_by_side(const cv::Mat& truth, const std::vector<std::pair<std::string, const cv::Mat*>>& views) {
  std::vector<cv::Mat> tiles{truth.clone()};
  std::vector<std::string> labels{"ground truth"};
  for (const auto& [name, img] : views) {
    tiles.push_back(img && !img->empty() ? img->clone() : cv::Mat::zeros(truth.size(), truth.type()));
    labels.push_back(img && !img->empty() ? name : name + ": n/a");
  }
  while (tiles.size() % 3) tiles.push_back(cv::Mat::zeros(truth.size(), truth.type())), labels.emplace_back();
  for (size_t i = 0; i < tiles.size(); ++i)
    cv::putText(tiles[i], labels[i], {8, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {255, 255, 0}, 2);
  std::vector<cv::Mat> rows;
  for (size_t i = 0; i < tiles.size(); i += 3) {
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>{tiles[i], tiles[i + 1], tiles[i + 2]}, row);
    rows.push_back(row);
  }
  cv::Mat out;
  cv::vconcat(rows, out);
  cv::cvtColor(out, out, cv::COLOR_RGB2BGR);
  return out;
}

// The model as it stood once the frame captured at `time` was processed: the operator's
// views use only what was known when the newest frame they have was taken.
struct TimedModel {
  TimePoint time;
  std::shared_ptr<const carve::Mesh> mesh;
  std::shared_ptr<const recon::MapSnapshot> snapshot;
};

// The carved mesh in the renderer's layout.
void to_render_mesh(const carve::Mesh& m, std::vector<Eigen::Vector3f>& v, std::vector<std::array<uint32_t, 3>>& t) {
  v.clear();
  for (const auto& p : m.vertices) v.push_back(p.cast<float>());
  t = m.triangles;
}

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

std::expected<SimResult, std::string> run_simulation(const SimOptions& o, const Progress& progress) {
  // Every frame allocates and frees megabyte buffers (images, serialized messages). glibc
  // serves those with mmap/munmap by default, so each one costs page faults on first touch;
  // a third of the run went there. Keep them on the heap, where freed blocks are reused.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  // The output folder first: a failed or shorter run must not leave an earlier run's
  // figures or frames looking current.
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(o.out_dir) / "frames", ec);
  if (ec) return std::unexpected(fmt::format("{}: cannot create: {}", o.out_dir, ec.message()));
  fs::remove(fs::path(o.out_dir) / "metrics.json", ec);
  fs::remove(fs::path(o.out_dir) / "mesh.ply", ec);
  for (const auto& e : fs::directory_iterator(fs::path(o.out_dir) / "frames", ec))
    if (e.path().extension() == ".png" && e.path().filename().string().starts_with("frame_")) fs::remove(e.path(), ec);

  SimResult result;
  // The contract's modes exist even when no frame was scored.
  for (const char* m : {"delayed", "plane", "structure", "model", "shown"}) result.modes[m];
  SimClock clock;

  // Rendering: one headless GL context for the mock camera and the ground truth.
  auto gl = render::EglContext::create_headless();
  if (!gl) return std::unexpected(gl.error());
  result.renderer = fmt::format("{} ({})", (*gl)->renderer(), (*gl)->platform());
  // The remote's mock hardware. What the camera truly saw from, by capture time: the truth
  // the reconstruction is scored on.
  std::deque<std::pair<TimePoint, geo::Pose>> truth_at_capture;
  MockRemoteRig* rig_ptr = nullptr;
  auto rig = MockRemoteRig::create(o.rig, clock, o.width, o.height, o.seed, [&] {
    const geo::Pose p = rig_ptr->true_camera_pose();
    truth_at_capture.emplace_back(clock.now(), p);
    if (truth_at_capture.size() > 256) truth_at_capture.pop_front();
    return p;
  });
  if (!rig) return std::unexpected(rig.error());
  rig_ptr = rig->get();
  const auto& scene = (*rig)->scene;
  const geo::CameraIntrinsics camera = (*rig)->camera;
  const geo::GantryKinematics& kin = (*rig)->kinematics;
  const geo::Pose home = o.rig.home();
  mocks::SimArm& arm = *(*rig)->arm;
  drivers::WamDriver& wam = *(*rig)->wam;
  drivers::CameraDriver& camera_driver = *(*rig)->camera_driver;
  mocks::SceneRenderer& truth_renderer = *(*rig)->renderer;

  link::SimLink link(clock, {o.delay_s, o.rig.link_up_share, o.jitter_s, o.loss}, o.seed);
  site::RemoteConfig remote_config;
  remote_config.camera = camera;
  remote_config.jpeg_quality = o.rig.link_jpeg_quality;
  site::RemoteSite remote(clock, wam, camera_driver, kin, link.remote_end(), remote_config);

  // The reconstruction at the remote site, on each frame with the arm's (noisy) idea of the
  // camera pose; its mapping runs on its own thread, as on the rig.
  std::unique_ptr<recon::Reconstruction> reconstruction;
  NoisyKinematics noisy(o.rig.kinematic_noise, o.seed);
  std::vector<geo::Vec3> recon_truth, recon_estimate, recon_kinematic;
  // The bench and the space the camera moves in; a point outside is refused by the carver.
  carve::MapFollower carving(carve::WorkingVolume{{-0.9, -0.8, -0.2}, {0.9, 0.8, 1.3}, 0.5});
  std::deque<TimedModel> models;
  uint64_t mesh_version = 0, snapshot_version = UINT64_MAX;
  auto follow_map = [&](TimePoint captured) {
    auto events = reconstruction->events_since(carving.last_sequence());
    if (!events) return;   // the log is a million events long: not in a run like this
    const auto t0 = std::chrono::steady_clock::now();
    carving.apply(*events);
    if (!events->empty()) result.recon.carve_ms.push_back(ms_since(t0));
    auto snap = reconstruction->snapshot();
    if (carving.carver().version() == mesh_version && snap->version == snapshot_version) return;
    auto mesh = carving.carver().version() == mesh_version && !models.empty()
                    ? models.back().mesh
                    : std::make_shared<const carve::Mesh>(carving.carver().mesh());
    mesh_version = carving.carver().version();
    snapshot_version = snap->version;
    models.push_back({captured, std::move(mesh), std::move(snap)});
    if (models.size() > 64) models.pop_front();
  };
  if (o.rig.recon_enabled) {
    recon::ReconConfig rc;
    rc.tracker.camera = camera;
    rc.tracker.prior_sigma_m = std::max(o.rig.kinematic_noise.sigma_m, 1e-4);
    rc.tracker.prior_sigma_rad = std::max(o.rig.kinematic_noise.sigma_deg, 0.01) * kDeg;
    rc.mapper.ba.prior_sigma_m = rc.tracker.prior_sigma_m;
    rc.mapper.ba.prior_sigma_rad = rc.tracker.prior_sigma_rad;
    reconstruction = std::make_unique<recon::Reconstruction>(rc);
    remote.set_frame_observer([&](const drivers::Frame& f, const geo::Pose& T_kinematic) {
      // The camera's own pose at capture is the truth; the arm reports it with its errors.
      const auto it = std::find_if(truth_at_capture.rbegin(), truth_at_capture.rend(),
                                   [&](const auto& e) { return e.first <= f.capture_time; });
      if (it == truth_at_capture.rend()) return;
      const geo::Pose reported = noisy.report(T_kinematic);
      const cv::Mat rgb(f.image.height, f.image.width, f.image.channels == 3 ? CV_8UC3 : CV_8UC1,
                        const_cast<uint8_t*>(f.image.pixels.data()));
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = reconstruction->process(rgb, f.capture_time, reported);
      result.recon.tracking_ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      recon_truth.push_back(it->second.translation());
      recon_estimate.push_back(r.T_world_camera.translation());
      recon_kinematic.push_back(reported.translation());
      follow_map(f.capture_time);
    });
  }
  // The bus traffic as candump -L would log it from a real interface, timed from the start.
  std::FILE* can_log = nullptr;
  bool can_log_failed = false;
  const TimePoint log_start = clock.now();
  if (o.can_log) {
    const std::string path = (std::filesystem::path(o.out_dir) / "can.log").string();
    can_log = std::fopen(path.c_str(), "w");
    if (!can_log) return std::unexpected(fmt::format("{}: cannot open for writing", path));
    arm.bus().set_tap([&](const fw::CanFrame& f, TimePoint on_wire) {
      const auto us = std::chrono::duration_cast<std::chrono::microseconds>(on_wire - log_start).count();
      if (std::fputs((fw::format_candump({us, "sim0", f}) + "\n").c_str(), can_log) < 0) can_log_failed = true;
    });
  }
  struct CloseLog {
    std::FILE*& f;
    ~CloseLog() {
      if (f) std::fclose(f);
    }
  } close_log{can_log};

  // Waking the pucks takes a while of (simulated) time; the operator arrives after it.
  if (auto r = remote.start(); !r) return std::unexpected("remote site: " + r.error());

  // The operator, arriving once the arm is awake.
  MockOperatorRig operator_rig(o.rig, scene, clock, clock.now(), o.seed);
  drivers::PhantomDriver& master = operator_rig.master;
  site::OperatorSite op(clock, master, link.operator_end(), operator_rig.teleop, home);
  const double plane_depth = o.rig.plane_depth_fraction_of_reach * kin.reach();
  predict::Predictor predictor({plane_depth, 16}, camera);
  // Structure: the newest frame through the carved mesh (one texture slot, new every frame).
  // Model: the closest keyframes on it. Both as the operator's GPU would draw them.
  predict::ModelRenderConfig structure_config;
  structure_config.texture_slots = 1;
  auto structure_view = predict::ModelRenderer::create(camera, structure_config);
  if (!structure_view) return std::unexpected("structure view: " + structure_view.error());
  auto model_view = predict::ModelRenderer::create(camera);
  if (!model_view) return std::unexpected("model view: " + model_view.error());
  predict::ModeSelectorConfig selector_config;
  selector_config.forced = o.forced_mode;
  predict::ModeSelector selector(selector_config);
  std::shared_ptr<const carve::Mesh> uploaded;
  std::vector<Eigen::Vector3f> mesh_vertices;
  std::vector<std::array<uint32_t, 3>> mesh_triangles;
  std::vector<predict::ModelKeyframe> model_keyframes;   // the snapshot's, as the renderer takes them
  uint64_t model_snapshot = UINT64_MAX;
  // The poses frames arrived with, by capture time: the map's keyframes, refined by vision,
  // differ from them by the camera's mounting error, which the model view must follow.
  std::deque<std::pair<TimePoint, geo::Pose>> received;
  geo::Pose T_link_map = geo::Pose::Identity();   // link pose -> map pose, in the camera frame
  cv::Mat structure_rgb, model_rgb, covered;


  const Duration tick = std::chrono::milliseconds(1);
  const Duration display_period = from_seconds(1.0 / o.display_hz);
  const TimePoint t0 = clock.now();
  const TimePoint end = t0 + from_seconds(o.duration_s);
  TimePoint next_display = t0;
  cv::Mat truth;
  int displayed = 0;
  for (int64_t k = 1; clock.now() < end; ++k) {
    clock.advance_to(t0 + k * tick);
    arm.advance_to(clock.now());
    op.master_tick();
    if (k % 10 == 0) op.send_command();
    if (k % 2 == 0) remote.control_tick(0.002);
    remote.camera_tick();
    op.receive();
    if (clock.now() < next_display) continue;
    next_display += display_period;
    ++displayed;
    if (progress) progress(seconds(clock.now() - t0) / o.duration_s);
    const auto& newest = op.newest_frame();
    if (!newest) continue;   // nothing has arrived yet: nothing to show or score

    if (received.empty() || received.back().first < newest->capture_time) {
      received.emplace_back(newest->capture_time, newest->T_world_camera);
      if (received.size() > 4096) received.pop_front();
    }
    const geo::Pose desired = op.desired();
    const auto t_start = std::chrono::steady_clock::now();
    const predict::Prediction pred = predictor.predict(*newest, desired);
    result.predict_ms.push_back(ms_since(t_start));
    result.render_ms["plane"].push_back(result.predict_ms.back());

    // What the model offered when the newest frame was taken.
    predict::ModeOffer offer;
    offer.plane = pred.mode == predict::Mode::Plane;
    const TimedModel* model = nullptr;
    for (auto it = models.rbegin(); it != models.rend() && !model; ++it)
      if (it->time <= newest->capture_time) model = &*it;
    structure_rgb.release();
    model_rgb.release();
    if (model) {
      const auto& mesh = model->mesh;
      const auto& snap = model->snapshot;
      if (snap->version != model_snapshot) {
        model_snapshot = snap->version;
        model_keyframes.clear();
        geo::Vec3 dt = geo::Vec3::Zero(), dr = geo::Vec3::Zero();
        int n = 0;
        for (const auto& k : snap->keyframes) {
          model_keyframes.push_back({k.id(), k.image->rgb, k.image->camera, k.T_world_camera});
          const auto it = std::lower_bound(received.begin(), received.end(), k.image->capture_time,
                                           [](const auto& e, TimePoint t) { return e.first < t; });
          if (it == received.end() || it->first != k.image->capture_time) continue;
          const geo::Pose d = it->second.inverse() * k.T_world_camera;
          dt += d.translation();
          dr += geo::log_rotation(d.linear());
          ++n;
        }
        // The mean offset (small: millimetres and tenths of a degree), once a few keyframes say.
        if (n >= 3) {
          T_link_map = geo::Pose::Identity();
          T_link_map.linear() = geo::exp_rotation(dr / n);
          T_link_map.translation() = dt / n;
        }
      }
      // Pixels a view does not texture show the plane warp.
      auto composite = [&](cv::Mat& view) {
        cv::Mat filled = pred.rgb.clone();
        view.copyTo(filled, covered);
        view = filled;
      };
      // Ids above the reconstruction's: the newest frame textures the views too. Both in the
      // map's convention, like the mesh.
      const predict::ModelKeyframe newest_kf{0x80000000u | newest->sequence, newest->rgb, newest->intrinsics,
                                             newest->T_world_camera * T_link_map};
      const bool carved = mesh && mesh->triangles.size() >= selector_config.min_facets;
      if (carved && mesh != uploaded) {
        to_render_mesh(*mesh, mesh_vertices, mesh_triangles);
        if (auto e = (*structure_view)->set_mesh(mesh_vertices, mesh_triangles); !e) return std::unexpected(e.error());
        if (auto e = (*model_view)->set_mesh(mesh_vertices, mesh_triangles); !e) return std::unexpected(e.error());
        uploaded = mesh;
      }
      // Structure: through the carved mesh, or before there is one, through the map points
      // the newest frame sees, triangulated in its image.
      auto t = std::chrono::steady_clock::now();
      bool surface = carved;
      if (!carved && !snap->points.empty()) {
        std::vector<geo::Vec3> pts;
        for (const auto& p : snap->points) pts.push_back(p.X);
        const auto ps = predict::triangulate_in_view(pts, newest_kf.T_world_camera, newest->intrinsics);
        offer.mesh_facets = ps.triangles.size();
        surface = !ps.triangles.empty();
        if (surface) {
          if (auto e = (*structure_view)->set_mesh(ps.vertices, ps.triangles); !e) return std::unexpected(e.error());
          uploaded.reset();   // the structure view no longer holds the carved mesh
        }
      }
      if (surface) {
        auto st = (*structure_view)->render(desired * T_link_map, {&newest_kf}, structure_rgb, &covered);
        if (!st) return std::unexpected("structure view: " + st.error());
        offer.structure_coverage = st->coverage;
        composite(structure_rgb);
        result.render_ms["structure"].push_back(ms_since(t));
      }

      if (carved) {
        offer.mesh_facets = mesh->triangles.size();
        // Only keyframes the operator had: taken no later than the newest frame (the
        // snapshot, of that time, already says so; the check keeps it true if that changes).
        std::vector<geo::Pose> poses;
        std::vector<size_t> known;
        for (size_t i = 0; i < model_keyframes.size(); ++i)
          if (snap->keyframes[i].image->capture_time <= newest->capture_time) {
            poses.push_back(model_keyframes[i].T_world_camera);
            known.push_back(i);
          }
        // The newest frame is a candidate too: it is often the closest of all, and then it
        // dominates the blend.
        poses.push_back(newest_kf.T_world_camera);
        std::vector<const predict::ModelKeyframe*> chosen;
        for (size_t i :
             predict::closest_keyframes(desired * T_link_map, poses, static_cast<size_t>(o.model_keyframes), plane_depth))
          chosen.push_back(i < known.size() ? &model_keyframes[known[i]] : &newest_kf);
        offer.keyframes_near = chosen.size() - std::count(chosen.begin(), chosen.end(), &newest_kf);
        t = std::chrono::steady_clock::now();
        auto mv = (*model_view)->render(desired * T_link_map, chosen, model_rgb, &covered);
        if (!mv) return std::unexpected("model view: " + mv.error());
        offer.model_coverage = mv->coverage;
        composite(model_rgb);
        result.render_ms["model"].push_back(ms_since(t));
      }
    }
    const predict::Mode shown_mode = selector.choose(offer);
    const cv::Mat& shown = shown_mode == predict::Mode::Model       ? model_rgb
                           : shown_mode == predict::Mode::Structure ? structure_rgb
                           : shown_mode == predict::Mode::Plane     ? pred.rgb
                                                                    : newest->rgb;

    if (auto r = truth_renderer.render(desired, truth); !r) return std::unexpected("ground truth: " + r.error());
    const bool moving = is_moving(desired, newest->T_world_camera);
    ++result.frames;
    if (moving) ++result.moving_frames;
    score(result.modes["delayed"], newest->rgb, truth, moving);
    // The predictor's output is scored as "plane"; the frames where it fell back to the
    // delayed image are counted, not hidden. Structure and model on the frames they rendered.
    score(result.modes["plane"], pred.rgb, truth, moving);
    if (!structure_rgb.empty()) score(result.modes["structure"], structure_rgb, truth, moving);
    if (!model_rgb.empty()) score(result.modes["model"], model_rgb, truth, moving);
    score(result.modes["shown"], shown, truth, moving);
    ++result.mode_frames[std::string(predict::mode_name(shown_mode))];

    if (o.save_frames || (o.preview_every > 0 && result.frames % o.preview_every == 1)) {
      const std::string path = (fs::path(o.out_dir) / "frames" / fmt::format("frame_{:05d}.png", result.frames)).string();
      const std::string shown_label = fmt::format("shown: {}", predict::mode_name(shown_mode));
      if (!cv::imwrite(path, side_by_side(truth, {{"delayed", &newest->rgb},
                                                  {"plane", &pred.rgb},
                                                  {"structure", &structure_rgb},
                                                  {"model", &model_rgb},
                                                  {shown_label, &shown}})))
        return std::unexpected(fmt::format("{}: could not write the PNG", path));
      result.saved_frames.push_back(path);
    }
  }
  remote.stop();
  if (reconstruction) {
    reconstruction->wait_idle();
    auto& rf = result.recon;
    rf.enabled = true;
    const auto snap = reconstruction->snapshot();
    const auto c = reconstruction->counters();
    rf.ate_cm = trajectory_error_m(recon_estimate, recon_truth) * 100;
    rf.kinematics_ate_cm = trajectory_error_m(recon_kinematic, recon_truth) * 100;
    rf.point_err_cm = median(point_errors_m(*snap, scene)) * 100;
    rf.points = snap->points.size();
    rf.keyframes = snap->keyframes.size();
    rf.frames = c.frames;
    rf.lost_frames = c.lost;
    rf.relocalisations = c.relocalisations;
    rf.bootstrap_frames = c.bootstrapping;
    rf.keyframes_skipped_busy = c.keyframes_skipped_busy;
    rf.global_adjustments = c.global_adjustments;
    for (const auto& s : reconstruction->mapping_stats()) rf.mapping_ms.push_back(s.ms);
    follow_map(clock.now());
    const carve::Mesh mesh = carving.carver().mesh();
    rf.mesh_facets = mesh.triangles.size();
    rf.carve_refused = carving.counters().refused;
    rf.carve_moves = carving.counters().moves_applied;
    std::vector<double> facet_errors;
    for (const auto& t : mesh.triangles)
      facet_errors.push_back(scene.distance_to_surface((mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0));
    rf.mesh_err_cm = median(facet_errors) * 100;
    rf.mesh_err_p95_cm = percentile(facet_errors, 0.95) * 100;
    rf.mesh_path = (fs::path(o.out_dir) / "mesh.ply").string();
    if (auto w = carve::write_ply(mesh, rf.mesh_path); !w) return std::unexpected("the carved mesh: " + w.error());
  }

  const auto ac = wam.counters();
  const auto mc = master.counters();
  const auto cc = camera_driver.counters();
  const auto& rc = remote.counters();
  const auto& oc = op.counters();
  result.counters = {
      {"arm.cycles", double(ac.cycles)},
      {"arm.missing_replies", double(ac.missing_replies)},
      {"arm.bad_frames", double(ac.bad_frames)},
      {"arm.saturated_torques", double(ac.saturated_torques)},
      {"arm.watchdog_holds", double(ac.watchdog_holds)},
      {"arm.error_frames", double(ac.error_frames)},
      {"arm.limited_setpoints", double(ac.limited_setpoints)},
      {"can.frames_from_host", double(arm.bus().sim_counters().host_frames)},
      {"can.frames_from_pucks", double(arm.bus().sim_counters().node_frames)},
      {"master.reports", double(mc.reports)},
      {"master.bad_reports", double(mc.bad_reports)},
      {"master.sequence_gaps", double(mc.sequence_gaps)},
      {"master.read_errors", double(mc.read_errors)},
      {"master.reconnects", double(mc.reconnects)},
      {"master.device_faults", double(mc.device_faults)},
      {"master.unreachable_samples", double(operator_rig.human.unreachable())},
      {"camera.frames", double(cc.frames)},
      {"camera.dropped", double(cc.dropped)},
      {"link.up.sent", double(link.up.counters().sent)},
      {"link.up.lost", double(link.up.counters().lost)},
      {"link.down.sent", double(link.down.counters().sent)},
      {"link.down.lost", double(link.down.counters().lost)},
      {"link.down.bytes", double(link.down.counters().bytes)},
      {"remote.commands", double(rc.commands)},
      {"remote.ik_failures", double(rc.ik_failures)},
      {"remote.arm_errors", double(rc.arm_errors)},
      {"operator.frames_received", double(oc.frames_received)},
      {"operator.frames_rejected", double(oc.frames_rejected)},
      {"display.frames", double(displayed)},
  };
  if (can_log && (can_log_failed || std::fflush(can_log) != 0))
    return std::unexpected(fmt::format("{}/can.log: write failed (disk full?)", o.out_dir));
  if (wam.state().lifecycle == drivers::ArmLifecycle::Fault)
    return std::unexpected("the arm faulted during the run: " + wam.state().fault);
  return result;
}

}  // namespace pd::sim
