#include "core/recon/pose_solver.h"

#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Eigenvalues>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "core/recon/ceres_costs.h"

namespace pd::recon {

PoseEstimate refine_pose(const std::vector<Correspondence>& c, const geo::Pose& initial,
                         const std::optional<PosePrior>& prior, const PoseSolverConfig& config, bool with_covariance) {
  PoseParams p = to_params(initial);
  const double scale = config.focal_px / config.sigma_px;
  auto solve = [&](const std::vector<char>& use) {
    ceres::Problem problem;
    std::vector<ceres::ResidualBlockId> vision;
    for (size_t i = 0; i < c.size(); ++i) {
      if (!use[i]) continue;
      vision.push_back(problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<FixedPointCost, 2, 3, 3>(new FixedPointCost(p.R0_cw, c[i].X, c[i].x, scale)),
          new ceres::HuberLoss(config.huber_px / config.sigma_px), p.delta.data(), p.centre.data()));
    }
    ceres::ResidualBlockId prior_block = nullptr;
    if (prior)
      prior_block = problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PosePriorCost, 6, 3, 3>(
              new PosePriorCost(p.R0_cw, prior->T_world_camera, prior->sigma_m, prior->sigma_rad)),
          // Robust too: kinematics many sigmas from what vision sees (a knocked mount, a
          // slipped encoder) must give way rather than drag the pose.
          new ceres::CauchyLoss(3.0), p.delta.data(), p.centre.data());
    if (vision.empty() && !prior_block) return std::optional<Eigen::Matrix<double, 6, 6>>{};
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_QR;
    o.max_num_iterations = config.max_iterations;
    o.num_threads = 1;
    o.logging_type = ceres::SILENT;
    ceres::Solver::Summary s;
    ceres::Solve(o, &problem, &s);
    // What vision alone says: the covariance without the prior.
    if (!with_covariance) return std::optional<Eigen::Matrix<double, 6, 6>>{};
    if (prior_block) problem.RemoveResidualBlock(prior_block);
    if (vision.size() < 4) return std::optional<Eigen::Matrix<double, 6, 6>>{};
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    // Rank-deficient (vision cannot tell some direction): no covariance, rather than a
    // pseudo-inverse that would call that direction certain.
    co.null_space_rank = 0;
    co.min_reciprocal_condition_number = 1e-12;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks{{p.delta.data(), p.delta.data()},
                                                                {p.delta.data(), p.centre.data()},
                                                                {p.centre.data(), p.centre.data()}};
    if (!cov.Compute(blocks, &problem)) return std::optional<Eigen::Matrix<double, 6, 6>>{};
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
    cov.GetCovarianceMatrix({p.delta.data(), p.centre.data()}, C.data());
    // delta perturbs R_camera_world on the left (in the camera frame); the same error of
    // R_world_camera, as a world rotation vector, is -R_world_camera delta.
    const geo::Mat3 R_wc = from_params(p).linear();
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
    J.topLeftCorner<3, 3>() = -R_wc;
    return std::optional<Eigen::Matrix<double, 6, 6>>(J * C * J.transpose());
  };

  std::vector<char> use(c.size(), 1);
  PoseEstimate e;
  e.covariance = solve(use);
  // Once more without the outliers the first pass found, as PTAM's tracker does.
  const geo::Pose T = from_params(p);
  const geo::Pose T_cw = T.inverse();
  auto error_px = [&](size_t i) {
    const geo::Vec3 Xc = T_cw * c[i].X;
    if (Xc.z() <= 1e-6) return 1e9;
    return (Xc.head<2>() / Xc.z() - c[i].x).norm() * config.focal_px;
  };
  size_t outliers = 0;
  for (size_t i = 0; i < c.size(); ++i)
    if (error_px(i) > config.inlier_px) {
      use[i] = 0;
      ++outliers;
    }
  if (with_covariance && outliers > 0 && outliers < c.size()) e.covariance = solve(use);
  e.T_world_camera = from_params(p);
  const geo::Pose T_final_cw = e.T_world_camera.inverse();
  e.inlier.assign(c.size(), 0);
  double sum = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const geo::Vec3 Xc = T_final_cw * c[i].X;
    if (Xc.z() <= 1e-6) continue;
    const double err = (Xc.head<2>() / Xc.z() - c[i].x).norm() * config.focal_px;
    if (err <= config.inlier_px) {
      e.inlier[i] = 1;
      ++e.inliers;
      sum += err * err;
    }
  }
  e.rms_px = e.inliers ? std::sqrt(sum / e.inliers) : 0.0;
  return e;
}

std::optional<PoseEstimate> ransac_pose(const std::vector<Correspondence>& c, const std::optional<PosePrior>& prior,
                                        const PoseSolverConfig& config, int min_inliers, bool with_covariance) {
  if (static_cast<int>(c.size()) < std::max(min_inliers, 6)) return std::nullopt;
  std::vector<cv::Point3d> obj(c.size());
  std::vector<cv::Point2d> img(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    obj[i] = {c[i].X.x(), c[i].X.y(), c[i].X.z()};
    img[i] = {c[i].x.x(), c[i].x.y()};
  }
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, config.ransac_iterations,
                            static_cast<float>(config.ransac_threshold_px / config.focal_px), 0.99, inliers,
                            cv::SOLVEPNP_AP3P);
  } catch (const cv::Exception&) {
    ok = false;   // degenerate samples (all points on a line); the caller treats it as no pose
  }
  if (!ok || static_cast<int>(inliers.size()) < min_inliers) return std::nullopt;
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  geo::Mat3 R_cw;
  cv::cv2eigen(Rcv, R_cw);
  const geo::Vec3 t_cw(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  const geo::Pose T_wc = geo::make_pose(R_cw.transpose(), -R_cw.transpose() * t_cw);
  std::vector<Correspondence> consensus;
  consensus.reserve(inliers.size());
  for (int i : inliers) consensus.push_back(c[static_cast<size_t>(i)]);
  PoseEstimate e = refine_pose(consensus, T_wc, prior, config, with_covariance);
  // Report inliers over all the correspondences, not only the consensus set.
  const geo::Pose T_cw = e.T_world_camera.inverse();
  e.inlier.assign(c.size(), 0);
  e.inliers = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const geo::Vec3 Xc = T_cw * c[i].X;
    if (Xc.z() > 1e-6 && (Xc.head<2>() / Xc.z() - c[i].x).norm() * config.focal_px <= config.inlier_px) {
      e.inlier[i] = 1;
      ++e.inliers;
    }
  }
  if (e.inliers < min_inliers) return std::nullopt;
  return e;
}

std::pair<double, double> confidence_95(const Eigen::Matrix<double, 6, 6>& covariance) {
  constexpr double kChi2_3dof_95 = 7.8147;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> rot(covariance.topLeftCorner<3, 3>());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pos(covariance.bottomRightCorner<3, 3>());
  return {std::sqrt(kChi2_3dof_95 * std::max(0.0, pos.eigenvalues().maxCoeff())),
          std::sqrt(kChi2_3dof_95 * std::max(0.0, rot.eigenvalues().maxCoeff()))};
}

}  // namespace pd::recon
