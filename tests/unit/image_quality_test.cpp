#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/predict/image_quality.h"

namespace pd::predict {
namespace {

TEST(ImageQuality, PsnrOfAKnownError) {
  cv::Mat a(48, 64, CV_8UC3, cv::Scalar(100, 120, 140));
  cv::Mat b = a + cv::Scalar(10, 10, 10);
  EXPECT_NEAR(psnr_db(a, b), 10.0 * std::log10(255.0 * 255.0 / 100.0), 1e-9);
  EXPECT_EQ(psnr_db(a, a), 100.0);
}

TEST(ImageQuality, SsimIsOneForEqualImagesAndDropsWithStructureLoss) {
  cv::Mat a(96, 128, CV_8UC3);
  cv::RNG(1).fill(a, cv::RNG::UNIFORM, 0, 255);
  EXPECT_NEAR(ssim(a, a), 1.0, 1e-6);
  cv::Mat shifted;
  cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 3, 0, 1, 0);
  cv::warpAffine(a, shifted, M, a.size());
  EXPECT_LT(ssim(a, shifted), 0.3);
  cv::Mat brighter = a * 0.9 + cv::Scalar::all(10);
  EXPECT_GT(ssim(a, brighter), 0.9);
}

}  // namespace
}  // namespace pd::predict
