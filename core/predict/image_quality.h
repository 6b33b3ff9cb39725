#pragma once
// Image-quality scores of a prediction against ground truth.
#include <opencv2/core.hpp>

namespace pd::predict {

// Peak signal-to-noise ratio over all channels, 8-bit images; capped at 100 dB for equal images.
double psnr_db(const cv::Mat& a, const cv::Mat& b);
// Mean structural similarity (Wang et al. 2004: 11x11 Gaussian window, sigma 1.5) on luminance.
double ssim(const cv::Mat& a, const cv::Mat& b);

}  // namespace pd::predict
