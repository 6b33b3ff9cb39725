#include "console/sim/metrics_writer.h"

#include <cstdio>
#include <fstream>

#include <fmt/format.h>

#include "console/sim/statistics.h"

namespace pd::sim {

nlohmann::json metrics_json(const SimOptions& o, const SimResult& r) {
  nlohmann::json j;
  j["duration_s"] = o.duration_s;
  j["delay_s"] = o.delay_s;
  j["frames"] = r.frames;
  j["moving_frames"] = r.moving_frames;
  j["seed"] = o.seed;
  j["size"] = {o.width, o.height};
  j["renderer"] = r.renderer;
  nlohmann::json modes = nlohmann::json::object();
  for (const auto& [name, s] : r.modes)
    modes[name] = {{"psnr_db", mean(s.psnr)},
                   {"ssim", mean(s.ssim)},
                   {"psnr_db_moving", mean(s.psnr_moving)},
                   {"ssim_moving", mean(s.ssim_moving)}};
  j["modes"] = modes;
  j["mode_frames"] = r.mode_frames;
  nlohmann::json share = nlohmann::json::object(), p50 = nlohmann::json::object(), p99 = nlohmann::json::object();
  for (const char* m : {"delayed", "plane", "structure", "model"}) {
    const auto f = r.mode_frames.find(m);
    share[m] = r.frames > 0 ? (f == r.mode_frames.end() ? 0.0 : f->second / static_cast<double>(r.frames)) : 0.0;
    const auto t = r.render_ms.find(m);
    p50[m] = t == r.render_ms.end() || t->second.empty() ? nlohmann::json(nullptr) : nlohmann::json(percentile(t->second, 0.50));
    p99[m] = t == r.render_ms.end() || t->second.empty() ? nlohmann::json(nullptr) : nlohmann::json(percentile(t->second, 0.99));
  }
  j["mode_share"] = share;
  j["timing"] = {{"predict_ms_p50", percentile(r.predict_ms, 0.50)},
                 {"predict_ms_p99", percentile(r.predict_ms, 0.99)},
                 {"render_ms_p50", p50},
                 {"render_ms_p99", p99}};
  j["counters"] = r.counters;
  // Null figures when the reconstruction is off or saw too little to score.
  const auto& rf = r.recon;
  auto value = [&](double v) { return rf.enabled ? nlohmann::json(v) : nlohmann::json(nullptr); };
  auto count = [&](uint64_t v) { return rf.enabled ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j["recon"] = {{"ate_cm", value(rf.ate_cm)},
                {"kinematics_ate_cm", value(rf.kinematics_ate_cm)},
                {"point_err_cm", value(rf.point_err_cm)},
                {"points", count(rf.points)},
                {"keyframes", count(rf.keyframes)},
                {"tracking_ms_p50", value(percentile(rf.tracking_ms, 0.50))},
                {"tracking_ms_p99", value(percentile(rf.tracking_ms, 0.99))},
                {"lost_frames", count(rf.lost_frames)},
                {"frames", count(rf.frames)},
                {"relocalisations", count(rf.relocalisations)},
                {"bootstrap_frames", count(rf.bootstrap_frames)},
                {"keyframes_skipped_busy", count(rf.keyframes_skipped_busy)},
                {"global_adjustments", count(rf.global_adjustments)},
                {"mapping_ms_p50", value(percentile(rf.mapping_ms, 0.50))},
                {"mesh_facets", count(rf.mesh_facets)},
                {"mesh_err_cm", value(rf.mesh_err_cm)},
                {"mesh_err_p95_cm", value(rf.mesh_err_p95_cm)},
                {"carve_moves", count(rf.carve_moves)},
                {"carve_ms_p50", value(percentile(rf.carve_ms, 0.50))},
                {"carve_ms_p99", value(percentile(rf.carve_ms, 0.99))},
                {"carve_refused", count(rf.carve_refused)}};
  return j;
}

std::expected<void, std::string> write_metrics(const std::string& path, const nlohmann::json& metrics) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    if (!f) return std::unexpected(fmt::format("{}: cannot open for writing", tmp));
    f << metrics.dump(2) << "\n";
    if (!f.flush()) {
      std::remove(tmp.c_str());
      return std::unexpected(fmt::format("{}: write failed", tmp));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return std::unexpected(fmt::format("{}: rename failed", path));
  }
  return {};
}

}  // namespace pd::sim
