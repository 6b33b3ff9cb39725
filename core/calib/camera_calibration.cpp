#include "core/calib/camera_calibration.h"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace pd::calib {
namespace {

cv::Mat to_cv(const geo::Mat3& R) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = R(r, c);
  return m;
}
cv::Mat to_cv(const geo::Vec3& t) { return (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z()); }

geo::Pose from_rvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  geo::Mat3 Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  return geo::make_pose(Re, {tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)});
}

}  // namespace

int CalibrationResult::used_views() const {
  int n = 0;
  for (const auto& v : views) n += v.found;
  return n;
}

std::expected<Chessboard, std::string> parse_pattern(const std::string& spec, double square_m) {
  const std::string prefix = "chessboard:";
  if (!spec.starts_with(prefix)) return std::unexpected(fmt::format("'{}': expected chessboard:COLSxROWS", spec));
  const std::string dims = spec.substr(prefix.size());
  const size_t x = dims.find('x');
  int cols = 0, rows = 0;
  try {
    if (x == std::string::npos) throw std::invalid_argument("x");
    size_t a = 0, b = 0;
    cols = std::stoi(dims.substr(0, x), &a);
    rows = std::stoi(dims.substr(x + 1), &b);
    if (a != x || b != dims.size() - x - 1) throw std::invalid_argument("tail");
  } catch (const std::exception&) {
    return std::unexpected(fmt::format("'{}': expected chessboard:COLSxROWS (inner corners, e.g. chessboard:9x6)", spec));
  }
  if (cols < 3 || rows < 3 || cols > 100 || rows > 100)
    return std::unexpected(fmt::format("'{}': {}x{} inner corners (3 to 100 each)", spec, cols, rows));
  if (!(square_m > 0 && square_m < 1)) return std::unexpected(fmt::format("square {} m (must be in (0, 1))", square_m));
  return Chessboard{cols, rows, square_m};
}

std::expected<CalibrationResult, std::string> calibrate_camera(const std::vector<NamedImage>& images,
                                                               const Chessboard& board) {
  if (images.empty()) return std::unexpected(std::string("no images"));
  const cv::Size pattern(board.cols, board.rows);
  std::vector<cv::Point3f> object;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.cols; ++c)
      object.emplace_back(static_cast<float>(c * board.square_m), static_cast<float>(r * board.square_m), 0.0f);
  CalibrationResult result;
  std::vector<std::vector<cv::Point3f>> objects;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<size_t> used;
  cv::Size size;
  for (size_t i = 0; i < images.size(); ++i) {
    ViewResult v;
    v.name = images[i].name;
    cv::Mat grey;
    if (images[i].image.channels() == 3) cv::cvtColor(images[i].image, grey, cv::COLOR_BGR2GRAY);
    else grey = images[i].image;
    if (grey.empty()) {
      result.views.push_back(v);
      continue;
    }
    if (size.area() == 0) size = grey.size();
    if (grey.size() != size)
      return std::unexpected(fmt::format("{}: {}x{}, the first image is {}x{}", v.name, grey.cols, grey.rows, size.width, size.height));
    std::vector<cv::Point2f> c;
    v.found = cv::findChessboardCorners(grey, pattern, c, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (v.found) {
      cv::cornerSubPix(grey, c, {11, 11}, {-1, -1}, {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 1e-4});
      corners.push_back(std::move(c));
      objects.push_back(object);
      used.push_back(i);
    }
    result.views.push_back(v);
  }
  if (corners.size() < 3)
    return std::unexpected(fmt::format("the {}x{} board was found in {} of {} images; at least 3 are needed",
                                       board.cols, board.rows, corners.size(), images.size()));
  cv::Mat K, dist;
  std::vector<cv::Mat> rvecs, tvecs;
  result.rms_px = cv::calibrateCamera(objects, corners, size, K, dist, rvecs, tvecs, 0,
                                      {cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-12});
  auto& k = result.intrinsics;
  k.width = size.width;
  k.height = size.height;
  k.fx = K.at<double>(0, 0), k.fy = K.at<double>(1, 1), k.cx = K.at<double>(0, 2), k.cy = K.at<double>(1, 2);
  k.k1 = dist.at<double>(0), k.k2 = dist.at<double>(1), k.p1 = dist.at<double>(2), k.p2 = dist.at<double>(3),
  k.k3 = dist.at<double>(4);
  for (size_t u = 0; u < used.size(); ++u) {
    std::vector<cv::Point2f> back;
    cv::projectPoints(objects[u], rvecs[u], tvecs[u], K, dist, back);
    double se = 0;
    for (size_t j = 0; j < back.size(); ++j) {
      const cv::Point2f d = back[j] - corners[u][j];
      se += d.dot(d);
    }
    ViewResult& v = result.views[used[u]];
    v.rms_px = std::sqrt(se / static_cast<double>(back.size()));
    v.T_camera_board = from_rvec(rvecs[u], tvecs[u]);
  }
  return result;
}

std::expected<void, std::string> write_opencv_yaml(const CalibrationResult& r, const std::string& path) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) return std::unexpected(fmt::format("{}: cannot open for writing", path));
    const auto& k = r.intrinsics;
    fs << "image_width" << k.width << "image_height" << k.height;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1));
    fs << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(k.k1, k.k2, k.p1, k.p2, k.k3));
    fs << "avg_reprojection_error" << r.rms_px;
    fs << "nr_of_frames" << r.used_views();
  } catch (const cv::Exception& e) {
    return std::unexpected(fmt::format("{}: {}", path, e.what()));
  }
  return {};
}

std::expected<geo::CameraIntrinsics, std::string> read_opencv_yaml(const std::string& path) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) return std::unexpected(fmt::format("{}: cannot read", path));
    cv::Mat K, d;
    int w = 0, h = 0;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> d;
    fs["image_width"] >> w;
    fs["image_height"] >> h;
    if (K.rows != 3 || K.cols != 3) return std::unexpected(fmt::format("{}: camera_matrix: missing or not 3x3", path));
    if (d.total() != 5) return std::unexpected(fmt::format("{}: distortion_coefficients: {} values, expected 5", path, d.total()));
    if (w <= 0 || h <= 0) return std::unexpected(fmt::format("{}: image_width/image_height missing", path));
    K.convertTo(K, CV_64F);
    d.convertTo(d, CV_64F);
    geo::CameraIntrinsics k;
    k.width = w, k.height = h;
    k.fx = K.at<double>(0, 0), k.fy = K.at<double>(1, 1), k.cx = K.at<double>(0, 2), k.cy = K.at<double>(1, 2);
    const double* p = d.ptr<double>();
    k.k1 = p[0], k.k2 = p[1], k.p1 = p[2], k.p2 = p[3], k.k3 = p[4];
    if (!(k.fx > 0 && k.fy > 0)) return std::unexpected(fmt::format("{}: camera_matrix: focal lengths must be positive", path));
    return k;
  } catch (const cv::Exception& e) {
    return std::unexpected(fmt::format("{}: not an OpenCV calibration file: {}", path, e.what()));
  }
}

std::expected<HandEyeResult, std::string> calibrate_hand_eye(const std::vector<geo::Pose>& T_base_elbow,
                                                             const std::vector<geo::Pose>& T_camera_board) {
  if (T_base_elbow.size() != T_camera_board.size())
    return std::unexpected(fmt::format("{} arm poses but {} board poses", T_base_elbow.size(), T_camera_board.size()));
  if (T_base_elbow.size() < 3) return std::unexpected(fmt::format("{} pose pairs; at least 3 are needed", T_base_elbow.size()));
  std::vector<cv::Mat> R_g2b, t_g2b, R_t2c, t_t2c;
  for (size_t i = 0; i < T_base_elbow.size(); ++i) {
    R_g2b.push_back(to_cv(geo::Mat3(T_base_elbow[i].linear())));
    t_g2b.push_back(to_cv(geo::Vec3(T_base_elbow[i].translation())));
    R_t2c.push_back(to_cv(geo::Mat3(T_camera_board[i].linear())));
    t_t2c.push_back(to_cv(geo::Vec3(T_camera_board[i].translation())));
  }
  cv::Mat R, t;
  try {
    cv::calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c, R, t, cv::CALIB_HAND_EYE_PARK);
  } catch (const cv::Exception& e) {
    return std::unexpected(fmt::format("hand-eye: {}", e.what()));
  }
  geo::Mat3 Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  if (!Re.allFinite()) return std::unexpected(std::string("hand-eye: degenerate motion (rotate about at least two axes)"));
  HandEyeResult out;
  out.T_elbow_camera = geo::make_pose(Re, {t.at<double>(0), t.at<double>(1), t.at<double>(2)});
  // The board is fixed: each pair puts it somewhere in the base frame; they should agree.
  std::vector<geo::Pose> boards;
  for (size_t i = 0; i < T_base_elbow.size(); ++i) boards.push_back(T_base_elbow[i] * out.T_elbow_camera * T_camera_board[i]);
  geo::Vec3 mean = geo::Vec3::Zero();
  for (const auto& b : boards) mean += b.translation();
  mean /= static_cast<double>(boards.size());
  double se = 0, sa = 0;
  for (const auto& b : boards) {
    se += (b.translation() - mean).squaredNorm();
    const double a = geo::rotation_angle(b.linear(), boards.front().linear());
    sa += a * a;
  }
  out.residual_mm = 1000.0 * std::sqrt(se / static_cast<double>(boards.size()));
  out.residual_deg = std::sqrt(sa / static_cast<double>(boards.size())) * 180.0 / 3.14159265358979323846;
  return out;
}

}  // namespace pd::calib
