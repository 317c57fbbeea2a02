#pragma once
// What the host/link tests share: the link key, a test JPEG and a one-group Task for a query.

#include <cstdint>
#include <string>
#include <vector>

#include "grasp/image/jpeg.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/proto/messages.hpp"

namespace grasp::host_link::test {

inline const std::vector<std::uint8_t> kPsk(32, 0x33);
inline constexpr Box kTopShelf{0.5, 0.17, 0.8, 0.3};

inline std::vector<std::uint8_t> test_jpeg(int w = 64, int h = 48) {
  image::RgbImage img;
  img.resize(w, h);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(i * 7);
  return image::encode_jpeg(img, 80).value();
}

inline proto::TaskMsg task_for(const std::string& query, std::uint32_t id = 1) {
  proto::TaskMsg t;
  t.task_id = id;
  t.goal.instruction = "put the " + query + " on the top shelf";
  t.goal.workspace = default_workspace();
  Group g;
  g.query = query;
  g.region.name = "top shelf";
  g.region.boxes = {kTopShelf};
  g.region.bounds = Bounds{0.1, 0.9, 0.02, 0.32};
  t.goal.groups.push_back(g);
  return t;
}

}  // namespace grasp::host_link::test
