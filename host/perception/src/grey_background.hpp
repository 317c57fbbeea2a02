#pragma once
// The embedded detector's grey background guard (embedded_detector.hpp, "Grey background
// guard"): internal to grasp_perception, split out of embedded_detector.cpp.

#include <array>
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>

namespace grasp::perception::detail {

// Grey tones: value in 8-level bins x normalized blue-minus-red chroma in 0.025 bins.
constexpr int kToneVBins = 32;
constexpr int kToneCBins = 40;
constexpr std::size_t kToneBins = std::size_t{kToneVBins} * kToneCBins;
using ToneHistogram = std::array<std::uint32_t, kToneBins>;
using ToneMask = std::array<std::uint8_t, kToneBins>;  // 1 where a tone is background

// The background guard for grey: a grey table, a white shelf board, a painted wall are large
// flat areas of ONE tone (value and blue-red chroma), while a metal object is a small area of
// its own tones. Clears the background tones' pixels from `mask` (the grey mask over the work
// image `small_rgb`, `hsv` its HSV) and returns the fraction of the frame removed; `tone`,
// `hist` and `bg` are the caller's reused buffers.
double remove_grey_background(const cv::Mat& small_rgb, const cv::Mat& hsv, cv::Mat& mask, cv::Mat& tone,
                              ToneHistogram& hist, ToneMask& bg, double bin_fraction);

}  // namespace grasp::perception::detail
