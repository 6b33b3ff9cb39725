#include "core/recon/bundle_adjustment.h"

#include <cmath>

#include <ceres/ceres.h>

#include "core/recon/ceres_costs.h"

namespace pd::recon {
namespace {

class StopWhenAsked : public ceres::IterationCallback {
 public:
  explicit StopWhenAsked(const std::function<bool()>& stop) : stop_(stop) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return stop_() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<bool()>& stop_;
};

double rms_px(const BaProblem& p, const BaConfig& config, std::vector<double>* per_observation) {
  double sum = 0;
  if (per_observation) per_observation->assign(p.observations.size(), 0.0);
  for (size_t i = 0; i < p.observations.size(); ++i) {
    const auto& o = p.observations[i];
    const geo::Vec3 Xc = p.keyframes[o.keyframe].T_world_camera.inverse() * p.points[o.point].X;
    const double e = Xc.z() > 1e-6 ? (Xc.head<2>() / Xc.z() - o.x).norm() * config.focal_px : 1e6;
    sum += e * e;
    if (per_observation) (*per_observation)[i] = e;
  }
  return p.observations.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(p.observations.size()));
}

}  // namespace

BaResult bundle_adjust(BaProblem& p, const BaConfig& config) {
  BaResult result;
  result.initial_rms_px = rms_px(p, config, nullptr);
  std::vector<PoseParams> poses;
  poses.reserve(p.keyframes.size());
  for (const auto& k : p.keyframes) poses.push_back(to_params(k.T_world_camera));
  std::vector<Eigen::Vector3d> X;
  X.reserve(p.points.size());
  for (const auto& q : p.points) X.push_back(q.X);

  ceres::Problem problem;
  const double scale = config.focal_px / config.sigma_px;
  for (const auto& o : p.observations) {
    PoseParams& k = poses[o.keyframe];
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointCost, 2, 3, 3, 3>(new PointCost(k.R0_cw, o.x, scale)),
                             new ceres::HuberLoss(config.huber_px / config.sigma_px), k.delta.data(),
                             k.centre.data(), X[o.point].data());
  }
  for (size_t i = 0; i < p.keyframes.size(); ++i) {
    PoseParams& k = poses[i];
    if (!problem.HasParameterBlock(k.delta.data())) continue;
    if (p.keyframes[i].fixed) {
      problem.SetParameterBlockConstant(k.delta.data());
      problem.SetParameterBlockConstant(k.centre.data());
    } else {
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePriorCost, 6, 3, 3>(new PosePriorCost(
                                   k.R0_cw, p.keyframes[i].T_world_prior, config.prior_sigma_m, config.prior_sigma_rad)),
                               // As in tracking: one keyframe from a knocked mount must not drag the map.
                               new ceres::CauchyLoss(3.0), k.delta.data(), k.centre.data());
    }
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_SCHUR;
  o.max_num_iterations = config.max_iterations;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  StopWhenAsked stop(config.stop);
  if (config.stop) o.callbacks.push_back(&stop);
  ceres::Solver::Summary s;
  ceres::Solve(o, &problem, &s);
  result.iterations = static_cast<int>(s.iterations.size());
  result.converged = s.termination_type == ceres::CONVERGENCE;
  for (size_t i = 0; i < p.keyframes.size(); ++i)
    if (!p.keyframes[i].fixed) p.keyframes[i].T_world_camera = from_params(poses[i]);
  for (size_t i = 0; i < p.points.size(); ++i) p.points[i].X = X[i];
  result.final_rms_px = rms_px(p, config, &result.error_px);
  return result;
}

}  // namespace pd::recon
