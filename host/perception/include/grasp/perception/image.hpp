#pragma once
// The image type every detector takes: 8-bit RGB, interleaved, row-major, no padding.
// It owns its pixels so a decoder can reuse one buffer across frames (resize keeps capacity).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace grasp::perception {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height * 3 bytes, R G B R G B ...

  [[nodiscard]] std::size_t byte_size() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3U;
  }
  [[nodiscard]] bool valid() const noexcept { return width > 0 && height > 0 && pixels.size() == byte_size(); }
  void resize(int w, int h) {
    width = w;
    height = h;
    pixels.resize(byte_size());
  }
};

}  // namespace grasp::perception
