#pragma once
// GroundingDINO's image pre-processing as upstream does it, free of libtorch so it is unit-tested
// without the model (the libtorch backend, gdino.hpp, only wraps these buffers in tensors).
//
// Upstream (IDEA-Research/GroundingDINO, groundingdino/util/inference.py load_image):
//   RandomResize([800], max_size=1333) -> ToTensor -> Normalize(ImageNet mean, std)
// RandomResize with one size is datasets/transforms.py resize(), whose get_size_with_aspect_ratio
// keeps the aspect ratio: the short side becomes 800 unless the long side would then exceed 1333,
// in which case the short side becomes int(round(1333 * short / long)) (Python's round: half to
// even); the long side is int(short_side * long / short), truncated. A frame whose short side
// already has that length is left alone. 640x480 -> 1066x800, 1920x1080 -> 1333x750.
//
// The exported model has FIXED shapes (a trace bakes the feature-map sizes in), so the resized
// frame goes into a fixed canvas, top-left, the rest zero (the normalized value; upstream's
// nested_tensor_from_tensor_list pads a batch the same way), with the canvas's mask: 1 on padding,
// as upstream's NestedTensor mask. The model sees the mask (backbone feature masks, the sine
// position embedding and the deformable attention's valid ratios are all computed from it), so
// the padding does not change what the weights see of the frame, and the boxes come out
// normalized to the frame (the unpadded region), as upstream's do.
//
// A frame whose upstream size does not fit the canvas (a portrait frame on a landscape canvas)
// is scaled down further to fit, aspect kept, and the layout says so (`shrunk_to_fit`): export
// a canvas that holds every frame you feed it (1333x800 holds every landscape frame; 1333x1333
// every frame) to keep upstream's resolution.

#include <cstdint>
#include <vector>

#include "grasp/image/rgb_image.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::perception {

inline constexpr int kGdinoShortSide = 800;  // RandomResize([800], ...)
inline constexpr int kGdinoMaxSide = 1333;   // max_size=1333

struct ImageSize {
  int width = 0;
  int height = 0;
  friend bool operator==(const ImageSize&, const ImageSize&) = default;
};

// upstream get_size_with_aspect_ratio(image_size, size, max_size), returned as width x height.
ImageSize gdino_resize_size(ImageSize image, int short_side = kGdinoShortSide, int max_side = kGdinoMaxSide);

struct GdinoInputLayout {
  ImageSize canvas;            // the model's fixed input, W x H
  ImageSize resized;           // the frame after resizing, at the canvas's top-left
  bool shrunk_to_fit = false;  // the upstream size did not fit the canvas (see above)
};

// Fails on an empty image or canvas, or non-positive sides.
Result<GdinoInputLayout> gdino_input_layout(ImageSize image, ImageSize canvas, int short_side = kGdinoShortSide,
                                            int max_side = kGdinoMaxSide);

// The model's image inputs, reused frame after frame.
struct GdinoImageInput {
  std::vector<float> chw;                 // [3, H, W] RGB, (x / 255 - mean) / std; 0 on padding
  std::vector<std::uint8_t> mask;         // [H, W], 1 on padding, 0 on the frame
  std::vector<std::uint8_t> resized_rgb;  // scratch: the resized frame, RGB8
};

// Resizes `image` (bilinear when enlarging, area-averaged when shrinking, which is closer to
// upstream's antialiased PIL resize than plain bilinear) into the layout and fills `out`.
Status gdino_fill_input(const image::RgbImage& image, const GdinoInputLayout& layout, GdinoImageInput& out);

}  // namespace grasp::perception
