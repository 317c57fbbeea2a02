#include "grey_background.hpp"

#include <algorithm>
#include <cmath>

namespace grasp::perception::detail {
namespace {

// One tone covering this much of the frame is a flat grey surface (table, wall, board) in view.
constexpr double kGreySurfaceFraction = 0.10;

// kToneCBins * 2^16 / v, so the chroma bin is a multiply and a shift, not a division per pixel.
const std::array<std::int32_t, 256>& chroma_scale() {
  static const std::array<std::int32_t, 256> t = [] {
    std::array<std::int32_t, 256> a{};
    for (int v = 0; v < 256; ++v) a[static_cast<std::size_t>(v)] = (kToneCBins << 16) / std::max(v, 1);
    return a;
  }();
  return t;
}

// Bin of (value, (B - R) / value): value in 8-level bins, chroma in 1/kToneCBins steps from -0.5.
inline int tone_bin(const std::uint8_t* rgb, int v, const std::array<std::int32_t, 256>& scale) {
  const int vb = std::min(kToneVBins - 1, v >> 3);
  const int d = static_cast<int>(rgb[2]) - static_cast<int>(rgb[0]);
  const int cb = std::clamp(((d * scale[static_cast<std::size_t>(v)]) >> 16) + kToneCBins / 2, 0, kToneCBins - 1);
  return vb * kToneCBins + cb;
}

constexpr std::size_t tone_index(int vb, int cb) {
  return static_cast<std::size_t>(vb) * kToneCBins + static_cast<std::size_t>(cb);
}

// Tone bin of every grey pixel (into `tone`) and the histogram of them.
void tone_histogram(const cv::Mat& small_rgb, const cv::Mat& hsv, const cv::Mat& mask, cv::Mat& tone,
                    ToneHistogram& hist) {
  tone.create(mask.rows, mask.cols, CV_16U);
  const auto& scale = chroma_scale();
  for (int y = 0; y < mask.rows; ++y) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const std::uint8_t* px = small_rgb.ptr<std::uint8_t>(y);
    const std::uint8_t* h = hsv.ptr<std::uint8_t>(y);
    auto* t = tone.ptr<std::uint16_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (m[x] == 0) continue;
      const int b = tone_bin(px + 3 * static_cast<std::ptrdiff_t>(x), h[3 * x + 2], scale);
      t[x] = static_cast<std::uint16_t>(b);
      ++hist[static_cast<std::size_t>(b)];
    }
  }
}

// Every tone of at least `threshold` pixels, and its neighbours within one value and one chroma
// bin, is background. Returns whether any tone was.
bool mark_primary_tones(const ToneHistogram& hist, std::uint32_t threshold, ToneMask& bg) {
  bool any = false;
  for (int vb = 0; vb < kToneVBins; ++vb) {
    for (int cb = 0; cb < kToneCBins; ++cb) {
      if (hist[tone_index(vb, cb)] < threshold) continue;
      any = true;
      for (int dv = -1; dv <= 1; ++dv)
        for (int dc = -1; dc <= 1; ++dc) {
          const int v2 = vb + dv, c2 = cb + dc;
          if (v2 >= 0 && v2 < kToneVBins && c2 >= 0 && c2 < kToneCBins) bg[tone_index(v2, c2)] = 1;
        }
    }
  }
  return any;
}

// The same paint in another light: a tone of at least `minor` pixels is background too when it
// is within one value bin and three chroma bins of a primary tone (a board's lit top beside the
// wall), or up to six value bins DARKER at the same chroma (a side panel in shade). Not brighter:
// silver on a mid-grey table is brighter than the table. One step only, so a metal object's
// tones cannot chain their way into the table's.
void mark_relit_tones(const ToneHistogram& hist, std::uint32_t threshold, std::uint32_t minor, ToneMask& bg) {
  ToneMask primary{};
  for (std::size_t i = 0; i < hist.size(); ++i) primary[i] = hist[i] >= threshold ? 1 : 0;
  for (int vb = 0; vb < kToneVBins; ++vb) {
    for (int cb = 0; cb < kToneCBins; ++cb) {
      const auto i = tone_index(vb, cb);
      if (hist[i] < minor || primary[i] != 0) continue;
      bool near = false;
      // dv < 0 here means this tone is darker than the background tone it is compared with.
      for (int dv = -6; dv <= 1 && !near; ++dv)
        for (int dc = -3; dc <= 3 && !near; ++dc) {
          if (dv < -1 && std::abs(dc) > 1) continue;  // in shade: darker, same chroma
          const int v2 = vb - dv, c2 = cb + dc;
          near = v2 >= 0 && v2 < kToneVBins && c2 >= 0 && c2 < kToneCBins && primary[tone_index(v2, c2)] != 0;
        }
      if (near) bg[i] = 1;
    }
  }
}

// Clears the grey pixels whose tone is background; returns how many.
std::size_t clear_background_tones(const cv::Mat& tone, const ToneMask& bg, cv::Mat& mask) {
  std::size_t removed = 0;
  for (int y = 0; y < mask.rows; ++y) {
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    const auto* t = tone.ptr<std::uint16_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (m[x] != 0 && bg[t[x]] != 0) {
        m[x] = 0;
        ++removed;
      }
    }
  }
  return removed;
}

}  // namespace

// The background guard for grey: a grey table, a white shelf board, a painted wall are large
// flat areas of ONE tone (value and blue-red chroma), while a metal object is a small area of
// its own tones (silver and steel are a cooler grey than warm shelf paint, and brighter than a
// mid-grey table). Every tone that covers more than `bin_fraction` of the frame is background;
// pixels within one value bin and one chroma bin of one are removed from the grey mask. Tones
// rather than connected components, because a metal can standing on a grey board touches it
// and would be merged into the background component. Returns the fraction of the frame removed.
double remove_grey_background(const cv::Mat& small_rgb, const cv::Mat& hsv, cv::Mat& mask, cv::Mat& tone,
                              ToneHistogram& hist, ToneMask& bg, double bin_fraction) {
  hist.fill(0);
  bg.fill(0);
  tone_histogram(small_rgb, hsv, mask, tone, hist);
  // A tone is background when it is both a large part of the frame and comparable to the
  // dominant tone: a metal object close to the camera may cover a few percent of the frame in
  // one tone, but never a tenth of what the table or the wall covers.
  const std::uint32_t largest = *std::max_element(hist.begin(), hist.end());
  std::size_t grey_px = 0;
  for (const std::uint32_t n : hist) grey_px += n;
  // A grey surface is in view when one tone covers a tenth of the frame (the sim's flat-shaded
  // table, a wall), or grey covers 40 % of it in several tones (a table lit with a gradient).
  // Otherwise (a wood table) nothing grey is background.
  const double frame_px = static_cast<double>(mask.rows) * mask.cols;
  if (largest < kGreySurfaceFraction * frame_px && static_cast<double>(grey_px) < 0.4 * frame_px) return 0.0;
  const auto threshold =
      static_cast<std::uint32_t>(std::max({1.0, bin_fraction * frame_px, 0.1 * static_cast<double>(largest)}));
  if (!mark_primary_tones(hist, threshold, bg)) return 0.0;
  // Relit tones count from a quarter of bin_fraction.
  const auto minor = static_cast<std::uint32_t>(std::max(1.0, 0.25 * bin_fraction * mask.rows * mask.cols));
  mark_relit_tones(hist, threshold, minor, bg);
  const std::size_t removed = clear_background_tones(tone, bg, mask);
  return static_cast<double>(removed) / (static_cast<double>(mask.rows) * mask.cols);
}

}  // namespace grasp::perception::detail
