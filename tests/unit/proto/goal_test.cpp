#include "grasp/proto/goal.hpp"

#include <fstream>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace grasp {
namespace {

using nlohmann::json;

GoalState sample_goal() {
  GoalState g;
  g.instruction = "Place all the blue objects on the top shelf and the metal things on the bottom two shelves";
  g.workspace = default_workspace();
  Group blue;
  blue.query = "blue objects";
  blue.attributes.colours = {"blue"};
  blue.region.name = "top shelf";
  blue.region.boxes = {Box{0.5, 0.1667, 0.96, 0.2933}};
  blue.region.bounds = Bounds{0.0, 1.0, 0.0, 1.0 / 3.0};
  Group metal;
  metal.query = "metal things";
  metal.attributes.materials = {"metal"};
  metal.exclude = {"blue objects"};
  metal.region.name = "bottom two shelves";
  metal.region.boxes = {Box{0.5, 0.5, 0.96, 0.2933}, Box{0.5, 0.8333, 0.96, 0.2933}};
  metal.region.bounds = Bounds{0.0, 1.0, 1.0 / 3.0, 1.0};
  g.groups = {blue, metal};
  return g;
}

std::string error_of(const json& j) {
  auto r = goal_state_from_json(j);
  EXPECT_FALSE(r.ok()) << j.dump();
  return r.ok() ? std::string() : r.error().message;
}

TEST(GoalState, RoundTripsThroughJson) {
  const GoalState g = sample_goal();
  auto back = goal_state_from_json(to_json(g));
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(*back, g);
}

TEST(GoalState, RoundTripsThroughJsonText) {
  const GoalState g = sample_goal();
  auto back = goal_state_from_json(json::parse(to_json(g).dump()));
  ASSERT_TRUE(back.ok()) << back.error().describe();
  EXPECT_EQ(back->groups.size(), 2u);
  EXPECT_EQ(back->groups[1].exclude, std::vector<std::string>{"blue objects"});
  EXPECT_EQ(back->workspace.shelves.size(), 3u);
}

TEST(GoalState, DefaultWorkspaceHasThreeOrderedShelves) {
  const auto w = default_workspace();
  ASSERT_EQ(w.shelves.size(), 3u);
  EXPECT_EQ(w.shelves[0].name, "top");
  EXPECT_EQ(w.shelves[2].name, "bottom");
  EXPECT_LT(w.shelves[0].y_max, w.shelves[2].y_min);
  EXPECT_FALSE(w.exact_halves);
}

TEST(GoalState, RejectsNonObject) {
  auto r = goal_state_from_json(json::array());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kBadJson);
}

TEST(GoalState, ErrorNamesBoxCoordinateAndRange) {
  json j = to_json(sample_goal());
  j["groups"][1]["region"]["boxes"][0][2] = 1.7;
  EXPECT_EQ(error_of(j), "groups[1].region.boxes[0][2]: must be in [0,1], got 1.7");
}

TEST(GoalState, RejectsBoxSpillingOutOfImage) {
  json j = to_json(sample_goal());
  j["groups"][0]["region"]["boxes"][0] = json::array({0.9, 0.5, 0.4, 0.2});
  EXPECT_NE(error_of(j).find("groups[0].region.boxes[0]: box must lie inside the image"), std::string::npos);
}

TEST(GoalState, RejectsBoxWithWrongArity) {
  json j = to_json(sample_goal());
  j["groups"][0]["region"]["boxes"][0] = json::array({0.5, 0.5, 0.4});
  EXPECT_EQ(error_of(j), "groups[0].region.boxes[0]: must have 4 to 4 items, got 3");
}

TEST(GoalState, RejectsZeroSizedBox) {
  json j = to_json(sample_goal());
  j["groups"][0]["region"]["boxes"][0] = json::array({0.5, 0.5, 0.0, 0.2});
  EXPECT_NE(error_of(j).find("width and height must be > 0"), std::string::npos);
}

TEST(GoalState, RejectsRegionWithoutBoxes) {
  json j = to_json(sample_goal());
  j["groups"][0]["region"]["boxes"] = json::array();
  EXPECT_EQ(error_of(j), "groups[0].region.boxes: must have 1 to 16 items, got 0");
}

TEST(GoalState, RejectsUnknownField) {
  json j = to_json(sample_goal());
  j["groups"][0]["colour"] = "blue";
  EXPECT_EQ(error_of(j), "groups[0].colour: unknown field");
}

TEST(GoalState, RejectsMissingField) {
  json j = to_json(sample_goal());
  j["groups"][0].erase("query");
  EXPECT_EQ(error_of(j), "groups[0].query: missing");
}

TEST(GoalState, RejectsWrongTypeNamingIt) {
  json j = to_json(sample_goal());
  j["groups"][0]["query"] = 5;
  EXPECT_EQ(error_of(j), "groups[0].query: must be a string, got number");
}

TEST(GoalState, RejectsEmptyQuery) {
  json j = to_json(sample_goal());
  j["groups"][0]["query"] = "";
  EXPECT_EQ(error_of(j), "groups[0].query: must not be empty");
}

TEST(GoalState, RejectsInvertedBounds) {
  json j = to_json(sample_goal());
  j["groups"][0]["region"]["bounds"]["y_min"] = 0.9;
  j["groups"][0]["region"]["bounds"]["y_max"] = 0.1;
  EXPECT_NE(error_of(j).find("groups[0].region.bounds: y_min must be <= y_max"), std::string::npos);
}

TEST(GoalState, RejectsOverlappingShelves) {
  json j = to_json(sample_goal());
  j["workspace"]["shelves"][1]["y_min"] = 0.2;
  EXPECT_NE(error_of(j).find("workspace.shelves[1]: shelves must be ordered"), std::string::npos);
}

TEST(GoalState, RejectsCentreFractionOutOfRange) {
  json j = to_json(sample_goal());
  j["workspace"]["centre_fraction"] = 1.5;
  EXPECT_EQ(error_of(j), "workspace.centre_fraction: must be in [0,0.9], got 1.5");
}

TEST(GoalState, BoundsGroupCount) {
  json j = to_json(sample_goal());
  json many = json::array();
  for (std::size_t i = 0; i <= kMaxGroups; ++i) many.push_back(j["groups"][0]);
  j["groups"] = many;
  EXPECT_NE(error_of(j).find("groups: must have 0 to 32 items"), std::string::npos);
}

TEST(GoalState, BoundsInstructionLength) {
  json j = to_json(sample_goal());
  j["instruction"] = std::string(kMaxInstructionChars + 1, 'a');
  EXPECT_NE(error_of(j).find("instruction: must be at most 4096 characters"), std::string::npos);
}

TEST(GoalNormalize, LeavesNormalizedBoxesAlone) {
  std::vector<Box> boxes{{0.5, 0.5, 0.2, 0.2}, {0.9, 0.1, 0.2, 0.2}};
  const auto before = boxes;
  EXPECT_FALSE(normalize_boxes(boxes));
  EXPECT_EQ(boxes, before);
}

TEST(GoalNormalize, DividesByGlobalMaximaWhenAnyCoordinateExceedsOne) {
  // Pixel boxes over a 640x480 image whose largest corners are x=640, y=480.
  std::vector<Box> boxes{{320, 80, 640, 160}, {160, 400, 320, 160}};
  ASSERT_TRUE(normalize_boxes(boxes));
  EXPECT_DOUBLE_EQ(boxes[0].cx, 0.5);
  EXPECT_DOUBLE_EQ(boxes[0].w, 1.0);
  EXPECT_DOUBLE_EQ(boxes[0].cy, 80.0 / 480.0);
  EXPECT_DOUBLE_EQ(boxes[1].y_max(), 1.0);
  EXPECT_DOUBLE_EQ(boxes[1].h, 160.0 / 480.0);
}

TEST(GoalNormalize, ScalesAllGroupsAndBoundsTogether) {
  GoalState g = sample_goal();
  g.groups[0].region.boxes = {Box{100, 50, 200, 100}};
  g.groups[0].region.bounds = Bounds{0, 200, 0, 100};
  g.groups[1].region.boxes = {Box{300, 150, 200, 100}};
  g.groups[1].region.bounds = Bounds{200, 400, 100, 200};
  ASSERT_TRUE(normalize_goal_boxes(g));
  EXPECT_DOUBLE_EQ(g.groups[0].region.boxes[0].cx, 0.25);
  EXPECT_DOUBLE_EQ(g.groups[1].region.boxes[0].cy, 0.75);
  EXPECT_DOUBLE_EQ(g.groups[1].region.bounds.x_max, 1.0);
  EXPECT_DOUBLE_EQ(g.groups[0].region.bounds.y_max, 0.5);
  EXPECT_TRUE(goal_state_from_json(to_json(g)).ok());
}

// --- the schema file agrees with the C++ serializer ---

json load_schema() {
  std::ifstream in(std::string(GRASP_SCHEMA_DIR) + "/goal_state.schema.json");
  EXPECT_TRUE(in.good());
  return json::parse(in);
}

const json& resolve(const json& root, const json& node) {
  if (node.contains("$ref")) {
    const std::string ref = node["$ref"];
    return root["$defs"][ref.substr(std::string("#/$defs/").size())];
  }
  return node;
}

void expect_conforms(const json& root, const json& schema_node, const json& value, const std::string& path);

// An object against its (resolved) schema `s`: it must list exactly its properties in
// `required` (strict mode), and the serializer's keys must be exactly those.
void expect_object_conforms(const json& root, const json& s, const json& value, const std::string& path) {
  ASSERT_TRUE(value.is_object()) << path;
  EXPECT_EQ(s["additionalProperties"], false) << path;
  std::set<std::string> props, required, keys;
  for (const auto& [k, v] : s["properties"].items()) props.insert(k);
  for (const auto& k : s["required"]) required.insert(k.get<std::string>());
  for (const auto& [k, v] : value.items()) keys.insert(k);
  EXPECT_EQ(props, required) << path << ": strict mode needs every property required";
  EXPECT_EQ(keys, props) << path;
  for (const auto& [k, v] : value.items()) {
    std::string child = path;
    child.append(".").append(k);
    if (s["properties"].contains(k)) expect_conforms(root, s["properties"][k], v, child);
  }
}

// Walks value against schema (objects: expect_object_conforms).
void expect_conforms(const json& root, const json& schema_node, const json& value, const std::string& path) {
  const json& s = resolve(root, schema_node);
  const std::string type = s["type"];
  if (type == "object") {
    expect_object_conforms(root, s, value, path);
  } else if (type == "array") {
    ASSERT_TRUE(value.is_array()) << path;
    for (std::size_t i = 0; i < value.size(); ++i) {
      expect_conforms(root, s["items"], value[i], path + "[" + std::to_string(i) + "]");
    }
  } else if (type == "string") {
    EXPECT_TRUE(value.is_string()) << path;
  } else if (type == "number") {
    EXPECT_TRUE(value.is_number()) << path;
  } else if (type == "boolean") {
    EXPECT_TRUE(value.is_boolean()) << path;
  } else {
    ADD_FAILURE() << path << ": unexpected schema type " << type;
  }
  for (const char* banned : {"minimum", "maximum", "minItems", "maxItems", "exclusiveMinimum", "exclusiveMaximum"}) {
    EXPECT_FALSE(s.contains(banned)) << path << ": numeric constraints are checked in C++, not the schema";
  }
}

TEST(GoalSchema, SerializerOutputConformsToStrictSchema) {
  const json root = load_schema();
  GoalState g = sample_goal();
  g.groups[0].attributes = Attributes{{"red"}, {"plastic"}, {"round"}, {"small"}, {"cup"}};
  expect_conforms(root, root, to_json(g), "goal");
}

}  // namespace
}  // namespace grasp
