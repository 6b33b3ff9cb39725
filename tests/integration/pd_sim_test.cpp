// The whole rig on mock hardware, end to end: the acceptance figures.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "console/sim/metrics_writer.h"
#include "console/sim/rig_sim.h"
#include "console/sim/statistics.h"

namespace pd::sim {
namespace {

std::string temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("pd_sim_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(p);
  return p.string();
}

TEST(PdSim, EachModeUpTheHierarchyBeatsTheOneBelowWhileMoving) {
  SimOptions o;
  o.duration_s = 10.0;
  o.delay_s = 0.3;
  o.preview_every = 0;
  o.out_dir = temp_dir("standard");
  auto r = run_simulation(o);
  ASSERT_TRUE(r) << r.error();
  EXPECT_GT(r->frames, 250);
  EXPECT_GT(r->moving_frames, 100);
  EXPECT_LT(r->moving_frames, r->frames - 30);   // the script holds still at home and at each letter
  const double delayed = mean(r->modes.at("delayed").psnr_moving);
  const double plane = mean(r->modes.at("plane").psnr_moving);
  EXPECT_GE(plane, delayed + 2.0) << "plane " << plane << " dB, delayed " << delayed << " dB";
  EXPECT_GT(mean(r->modes.at("plane").ssim_moving), mean(r->modes.at("delayed").ssim_moving));
  // The hierarchy: plane from the first frame, then up as the model grows. Structure and
  // model are scored on the frames they rendered (from about a third into the run).
  int shown = 0;
  for (const auto& [mode, n] : r->mode_frames) shown += n;
  EXPECT_EQ(shown, r->frames);
  EXPECT_GT(r->mode_frames["plane"], 0);
  EXPECT_GT(r->mode_frames["model"] + r->mode_frames["structure"], r->frames / 3);
  const double structure = mean(r->modes.at("structure").psnr_moving);
  const double model = mean(r->modes.at("model").psnr_moving);
  EXPECT_GE(model, plane + 2.0) << "model " << model << " dB, plane " << plane << " dB";
  EXPECT_GE(model, delayed + 6.0) << "model " << model << " dB, delayed " << delayed << " dB";
  EXPECT_GE(structure, plane + 2.0) << "structure " << structure << " dB, plane " << plane << " dB";
  EXPECT_GT(mean(r->modes.at("model").ssim_moving), mean(r->modes.at("plane").ssim_moving));
  EXPECT_GE(mean(r->modes.at("shown").psnr_moving), plane + 2.0);
  // The rig ran clean: every cycle got its replies, every report arrived, nothing was lost.
  EXPECT_EQ(r->counters.at("arm.missing_replies"), 0);
  EXPECT_EQ(r->counters.at("arm.bad_frames"), 0);
  EXPECT_EQ(r->counters.at("master.bad_reports"), 0);
  EXPECT_EQ(r->counters.at("master.sequence_gaps"), 0);
  EXPECT_EQ(r->counters.at("master.unreachable_samples"), 0);
  EXPECT_EQ(r->counters.at("remote.ik_failures"), 0);
  EXPECT_GT(r->counters.at("remote.commands"), 900);
  // The reconstruction on the remote site's frames, with 1 mm / 0.2 deg kinematic noise and
  // a 3 mm / 0.3 deg hand-eye error: better than the kinematics, never lost.
  const auto& rf = r->recon;
  ASSERT_TRUE(rf.enabled);
  EXPECT_LT(rf.ate_cm, rf.kinematics_ate_cm);
  EXPECT_LT(rf.ate_cm, 0.5);
  EXPECT_LT(rf.point_err_cm, 1.0);
  EXPECT_EQ(rf.lost_frames, 0u);
  EXPECT_GT(rf.frames, 280u);
  EXPECT_GT(rf.keyframes, 5u);
  EXPECT_GT(rf.points, 500u);
  // The carving that follows the map: a surface within 2 cm of the bench, written out.
  EXPECT_GT(rf.mesh_facets, 1000u);
  EXPECT_LT(rf.mesh_err_cm, 1.0);
  EXPECT_LT(rf.mesh_err_p95_cm, 2.5);   // 1.65-1.80 cm on seeds 1-3; the mapping thread makes runs differ
  EXPECT_GT(std::filesystem::file_size(rf.mesh_path), 10000u);
  std::filesystem::remove_all(o.out_dir);
}

TEST(PdSim, SameSeedSameFiguresAndTheMetricsContract) {
  SimOptions o;
  o.duration_s = 2.5;
  o.jitter_s = 0.02;
  o.loss = 0.05;
  o.preview_every = 20;
  o.out_dir = temp_dir("repeat");
  auto a = run_simulation(o);
  auto b = run_simulation(o);
  ASSERT_TRUE(a && b);
  const auto ja = metrics_json(o, *a), jb = metrics_json(o, *b);
  // Delayed and plane depend on the seed alone; structure and model also on what the
  // mapping thread had finished by each frame, which the scheduler decides.
  EXPECT_EQ(ja["modes"]["delayed"], jb["modes"]["delayed"]);
  EXPECT_EQ(ja["modes"]["plane"], jb["modes"]["plane"]);
  EXPECT_EQ(ja["frames"], jb["frames"]);
  for (const char* key : {"duration_s", "delay_s", "frames", "modes", "timing"}) EXPECT_TRUE(ja.contains(key)) << key;
  for (const char* mode : {"delayed", "plane", "structure", "model", "shown"})
    for (const char* k : {"psnr_db", "ssim", "psnr_db_moving", "ssim_moving"}) EXPECT_TRUE(ja["modes"][mode].contains(k));
  for (const char* k : {"render_ms_p50", "render_ms_p99"})
    for (const char* mode : {"plane", "structure", "model"}) EXPECT_TRUE(ja["timing"][k].contains(mode)) << k << mode;
  EXPECT_TRUE(ja["timing"].contains("predict_ms_p50"));
  EXPECT_TRUE(ja["timing"].contains("predict_ms_p99"));
  for (const char* k : {"ate_cm", "point_err_cm", "points", "keyframes", "tracking_ms_p50", "tracking_ms_p99", "lost_frames"})
    EXPECT_TRUE(ja["recon"].contains(k)) << k;
  EXPECT_FALSE(a->saved_frames.empty());
  for (const auto& f : a->saved_frames) EXPECT_GT(std::filesystem::file_size(f), 10000u) << f;
  const std::string path = o.out_dir + "/metrics.json";
  ASSERT_TRUE(write_metrics(path, ja));
  std::ifstream in(path);
  EXPECT_EQ(nlohmann::json::parse(in)["modes"]["plane"], ja["modes"]["plane"]);
  std::filesystem::remove_all(o.out_dir);
}

TEST(PdSim, AnUnwritableOutputFolderIsAClearError) {
  SimOptions o;
  o.duration_s = 0.2;
  o.out_dir = "/proc/pd-sim-cannot-write-here";
  auto r = run_simulation(o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("/proc/pd-sim-cannot-write-here"), std::string::npos);
}

}  // namespace
}  // namespace pd::sim
