#include "core/predict/image_quality.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace pd::predict {

double psnr_db(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == b.type());
  const double l2 = cv::norm(a, b, cv::NORM_L2SQR);
  const double mse = l2 / static_cast<double>(a.total() * a.channels());
  if (mse <= 1e-10) return 100.0;
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double ssim(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == b.type());
  cv::Mat ga, gb;
  if (a.channels() == 3) {
    cv::cvtColor(a, ga, cv::COLOR_RGB2GRAY);
    cv::cvtColor(b, gb, cv::COLOR_RGB2GRAY);
  } else {
    ga = a;
    gb = b;
  }
  ga.convertTo(ga, CV_32F);
  gb.convertTo(gb, CV_32F);
  constexpr double C1 = (0.01 * 255) * (0.01 * 255), C2 = (0.03 * 255) * (0.03 * 255);
  const cv::Size win(11, 11);
  cv::Mat mu_a, mu_b, aa, bb, ab;
  cv::GaussianBlur(ga, mu_a, win, 1.5);
  cv::GaussianBlur(gb, mu_b, win, 1.5);
  cv::GaussianBlur(ga.mul(ga), aa, win, 1.5);
  cv::GaussianBlur(gb.mul(gb), bb, win, 1.5);
  cv::GaussianBlur(ga.mul(gb), ab, win, 1.5);
  const cv::Mat mu_aa = mu_a.mul(mu_a), mu_bb = mu_b.mul(mu_b), mu_ab = mu_a.mul(mu_b);
  const cv::Mat var_a = aa - mu_aa, var_b = bb - mu_bb, cov = ab - mu_ab;
  cv::Mat num = (2 * mu_ab + C1).mul(2 * cov + C2);
  cv::Mat den = (mu_aa + mu_bb + C1).mul(var_a + var_b + C2);
  cv::Mat map;
  cv::divide(num, den, map);
  return cv::mean(map)[0];
}

}  // namespace pd::predict
