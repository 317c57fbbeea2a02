#pragma once
// The one task the link tests send: "red objects" to the top shelf. Shared by the firmware
// link, host link and loopback integration tests so they agree on what a valid Task is.
#include <cstdint>
#include <string>
#include <utility>

#include "grasp/proto/goal.hpp"
#include "grasp/proto/messages.hpp"

namespace grasp::testing {

inline proto::TaskMsg red_objects_top_shelf_task(std::uint32_t task_id,
                                                 std::string instruction = "put the red objects on the top shelf") {
  proto::TaskMsg t;
  t.task_id = task_id;
  t.goal.instruction = std::move(instruction);
  t.goal.workspace = default_workspace();
  Group g;
  g.query = "red objects";
  g.region.name = "top shelf";
  g.region.boxes = {Box{0.5, 0.17, 0.8, 0.3}};
  g.region.bounds = Bounds{0.1, 0.9, 0.02, 0.32};
  t.goal.groups.push_back(g);
  return t;
}

}  // namespace grasp::testing
