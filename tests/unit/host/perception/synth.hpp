#pragma once
// Synthetic frames for detector tests: coloured primitives on a neutral table with lighting
// gradient, sensor noise and blur (like the simulator's renders), and "photo-like" scenes
// with shading, specular highlights, clutter and a JPEG round trip.

#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "grasp/image/rgb_image.hpp"

namespace grasp::perception::testing {

inline image::RgbImage to_rgb_image(const cv::Mat& rgb) {
  image::RgbImage img;
  img.resize(rgb.cols, rgb.rows);
  for (int y = 0; y < rgb.rows; ++y)
    std::memcpy(img.pixels.data() + static_cast<std::size_t>(y) * rgb.cols * 3, rgb.ptr(y),
                static_cast<std::size_t>(rgb.cols) * 3);
  return img;
}

// Neutral grey table lit from the left (gradient 0.75..1.15).
inline cv::Mat table(int w, int h, const cv::Scalar& rgb = {150, 148, 144}) {
  cv::Mat m(h, w, CV_8UC3, rgb);
  return m;
}

inline void lighting_and_noise(cv::Mat& m, double noise_sigma, std::uint32_t seed, double lo = 0.75, double hi = 1.15) {
  cv::Mat f;
  m.convertTo(f, CV_32FC3);
  for (int x = 0; x < f.cols; ++x) {
    const float g = static_cast<float>(lo + (hi - lo) * x / std::max(1, f.cols - 1));
    f.col(x) *= g;
  }
  cv::Mat noise(f.size(), CV_32FC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
  f += noise;
  f.convertTo(m, CV_8UC3);  // saturating
}

// Filled circle with radial shading and a white specular spot: a glossy ball in a photo.
inline void shaded_ball(cv::Mat& m, cv::Point c, int r, const cv::Scalar& rgb) {
  for (int k = r; k > 0; --k) {
    const double s = 0.7 + 0.3 * (1.0 - static_cast<double>(k) / r);
    cv::circle(m, c + cv::Point(-(r - k) / 3, -(r - k) / 3), k, rgb * s, cv::FILLED, cv::LINE_AA);
  }
  cv::circle(m, c + cv::Point(-r / 3, -r / 3), std::max(1, r / 6), {250, 250, 250}, cv::FILLED, cv::LINE_AA);
}

}  // namespace grasp::perception::testing
