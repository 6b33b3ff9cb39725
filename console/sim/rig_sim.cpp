#include "console/sim/rig_sim.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "console/common/heap_tuning.h"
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
#include "core/predict/predictor.h"
#include "core/predict/view_pipeline.h"
#include "core/render/egl_context.h"
#include "core/site/operator_site.h"
#include "core/link/sim_link.h"
#include "core/site/remote_model.h"
#include "core/site/remote_site.h"
#include "drivers/camera/camera_driver.h"
#include "drivers/phantom/phantom_driver.h"
#include "drivers/wam/wam_driver.h"
#include "mocks/camera/sim_camera_source.h"
#include "mocks/phantom/sim_phantom_bridge.h"
#include "mocks/wam/sim_arm.h"

namespace pd::sim {
namespace {

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

std::expected<SimResult, std::string> run_simulation(const SimOptions& o, const Progress& progress,
                                                     const ViewObserver& observer) {
  console::reuse_large_buffers();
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
  // camera pose; its mapping runs on its own thread, as on the rig. The model it makes
  // crosses the link to the operator as updates, as it does between pd-remote and pd-console.
  std::unique_ptr<site::RemoteModel> model;
  NoisyKinematics noisy(o.rig.kinematic_noise, o.seed);
  std::vector<geo::Vec3> recon_truth, recon_estimate, recon_kinematic;
  if (o.rig.recon_enabled) {
    model = std::make_unique<site::RemoteModel>(remote_model_config(o.rig, camera));
    remote.set_frame_observer([&](const drivers::Frame& f, const geo::Pose& T_kinematic) {
      // The camera's own pose at capture is the truth; the arm reports it with its errors.
      const auto it = std::find_if(truth_at_capture.rbegin(), truth_at_capture.rend(),
                                   [&](const auto& e) { return e.first <= f.capture_time; });
      if (it == truth_at_capture.rend()) return;
      const geo::Pose reported = noisy.report(T_kinematic);
      const cv::Mat rgb(f.image.height, f.image.width, f.image.channels == 3 ? CV_8UC3 : CV_8UC1,
                        const_cast<uint8_t*>(f.image.pixels.data()));
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = model->reconstruction().process(rgb, f.capture_time, reported);
      result.recon.tracking_ms.push_back(ms_since(t0));
      recon_truth.push_back(it->second.translation());
      recon_estimate.push_back(r.T_world_camera.translation());
      recon_kinematic.push_back(reported.translation());
      if (const auto carve_ms = model->follow()) result.recon.carve_ms.push_back(*carve_ms);
      remote.publish_model(*model->content());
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
  // The operator's views, as pd-console draws them: the model is what crossed the link.
  predict::ViewPipelineConfig view_config;
  view_config.predictor = {plane_depth, 16};
  view_config.selector.forced = o.forced_mode;
  view_config.model_keyframes = o.model_keyframes;
  auto pipeline = predict::ViewPipeline::create(camera, view_config);
  if (!pipeline) return std::unexpected(pipeline.error());
  predict::Views views;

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
    op.apply_model_updates();
    (*pipeline)->note_frames(op.take_frame_poses());
    if (clock.now() < next_display) continue;
    next_display += display_period;
    ++displayed;
    if (progress) progress(seconds(clock.now() - t0) / o.duration_s);
    const auto& newest = op.newest_frame();
    if (!newest) continue;   // nothing has arrived yet: nothing to show or score

    const geo::Pose desired = op.desired();
    const auto scene_model = op.model();
    if (auto r = (*pipeline)->render(*newest, desired, scene_model.get(), views); !r) return std::unexpected(r.error());
    if (auto r = truth_renderer.render(desired, truth); !r) return std::unexpected("ground truth: " + r.error());
    score_views(result, views, *newest, truth, is_moving(desired, newest->T_world_camera));
    if (o.save_frames || (o.preview_every > 0 && result.frames % o.preview_every == 1)) {
      const std::string path = (fs::path(o.out_dir) / "frames" / fmt::format("frame_{:05d}.png", result.frames)).string();
      if (!cv::imwrite(path, preview_sheet(truth, *newest, views)))
        return std::unexpected(fmt::format("{}: could not write the PNG", path));
      result.saved_frames.push_back(path);
    }
    if (observer) {
      const bool go_on = observer({views, *newest, scene_model.get(), seconds(clock.now() - t0),
                                   std::chrono::duration<double, std::milli>(clock.now() - newest->capture_time).count(),
                                   op.clutched(), op.master_buttons(), op.arm_report()});
      if (auto r = (*gl)->make_current(); !r) return std::unexpected("the simulation's renderer: " + r.error());
      if (!go_on) break;
    }
  }
  remote.stop();
  if (model) {
    auto* reconstruction = &model->reconstruction();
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
    model->follow();
    const auto& carving = model->carving();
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
      {"arm.bus_rx_overflows", double(ac.bus_rx_overflows)},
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
      {"remote.model_updates", double(rc.model_updates)},
      {"remote.model_snapshots", double(rc.model_snapshots)},
      {"operator.model_updates", double(oc.model_updates)},
      {"operator.model_refused", double(oc.model_refused)},
      {"display.frames", double(displayed)},
  };
  if (can_log && (can_log_failed || std::fflush(can_log) != 0))
    return std::unexpected(fmt::format("{}/can.log: write failed (disk full?)", o.out_dir));
  if (wam.state().lifecycle == drivers::ArmLifecycle::Fault)
    return std::unexpected("the arm faulted during the run: " + wam.state().fault);
  return result;
}

}  // namespace pd::sim
