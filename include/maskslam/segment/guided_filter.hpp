#pragma once

#include <opencv2/core.hpp>

namespace maskslam {

/// He, Sun and Tang's guided filter (TPAMI 2013): the output is locally an affine function of `guide`,
/// q = a_k I + b_k averaged over the (2r+1)^2 windows k covering each pixel, with a_k = cov(I, p) /
/// (var(I) + eps) and b_k = mean(p) - a_k mean(I). Windows are clipped at the image border (means over the
/// pixels inside). `guide` and `input` are CV_32FC1 of one size; eps is in squared guide units.
/// With subsample s > 1 it is the fast guided filter (He and Sun, arXiv:1505.00996): a_k and b_k and their
/// window means come from guide and input shrunk by s, with radius max(1, radius / s), and are upsampled
/// bilinearly before q = mean(a) I + mean(b) at full resolution; about s^2 times less work.
/// InputError for other types, mismatched sizes, radius < 1, eps <= 0 or subsample < 1.
cv::Mat guided_filter(const cv::Mat& guide, const cv::Mat& input, int radius, double eps, int subsample = 1);

}  // namespace maskslam
