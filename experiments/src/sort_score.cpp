#include "grasp/experiments/sort_score.hpp"

#include "grasp/experiments/ground_truth.hpp"
#include "grasp/sim/objects.hpp"

namespace grasp::experiments {
namespace {

bool parse_support(const std::string& s, sim::Support& out) {
  for (auto v : {sim::Support::kTable, sim::Support::kShelf, sim::Support::kHeld, sim::Support::kFloor}) {
    if (s == sim::to_string(v)) {
      out = v;
      return true;
    }
  }
  return false;
}

}  // namespace

Result<SortScore> score_sort(const GoalState& goal, std::span<const ObjectFinal> objects) {
  SortScore r;
  bool all_ok = true;
  for (const auto& o : objects) {
    auto idx = sim::find_object(o.name);
    if (!idx) return idx.error();
    const sim::ObjectSpec& spec = sim::catalogue()[*idx];
    ObjectScore s;
    s.name = o.name;
    s.where = std::string(sim::to_string(o.support));
    for (std::size_t g = 0; g < goal.groups.size() && s.group < 0; ++g) {
      if (object_matches_group(spec, goal.groups[g].query, goal.groups[g].exclude)) s.group = static_cast<int>(g);
    }
    const bool on_shelf = o.support == sim::Support::kShelf;
    if (s.group >= 0) {
      ++r.objects_of_interest;
      const auto& bounds = goal.groups[static_cast<std::size_t>(s.group)].region.bounds;
      s.placed_correctly = on_shelf && o.shelf_box && bounds.contains(o.shelf_box->cx, o.shelf_box->cy);
      s.misplaced = on_shelf && !s.placed_correctly;
      if (s.placed_correctly)
        ++r.placed_correctly;
      else
        all_ok = false;
    } else if (on_shelf || o.support == sim::Support::kFloor) {
      s.misplaced = true;
      all_ok = false;
    }
    if (s.misplaced) ++r.misplaced;
    r.objects.push_back(std::move(s));
  }
  r.success = all_ok && r.objects_of_interest > 0;
  return r;
}

Result<std::vector<ObjectFinal>> objects_from_sim_result(const nlohmann::json& j) {
  auto bad = [](const std::string& m) { return make_error(ErrorCode::kInvalidArgument, "sim result: " + m); };
  if (!j.is_object() || !j.contains("objects") || !j["objects"].is_array())
    return bad("objects: missing or not an array");
  std::vector<ObjectFinal> out;
  for (std::size_t i = 0; i < j["objects"].size(); ++i) {
    const auto& o = j["objects"][i];
    const std::string p = "objects[" + std::to_string(i) + "]";
    if (!o.is_object() || !o.contains("name") || !o["name"].is_string()) return bad(p + ".name: missing");
    if (!o.contains("support") || !o["support"].is_string()) return bad(p + ".support: missing");
    ObjectFinal f;
    f.name = o["name"].get<std::string>();
    if (!parse_support(o["support"].get<std::string>(), f.support)) return bad(p + ".support: unknown value");
    if (o.contains("shelf_image_box")) {
      const auto& b = o["shelf_image_box"];
      if (!b.is_array() || b.size() != 4) return bad(p + ".shelf_image_box: must be [cx,cy,w,h]");
      for (const auto& v : b) {
        if (!v.is_number()) return bad(p + ".shelf_image_box: must be [cx,cy,w,h]");
      }
      f.shelf_box = Box{b[0].get<double>(), b[1].get<double>(), b[2].get<double>(), b[3].get<double>()};
    }
    out.push_back(std::move(f));
  }
  return out;
}

nlohmann::json to_json(const SortScore& s) {
  nlohmann::json objects = nlohmann::json::array();
  for (const auto& o : s.objects) {
    objects.push_back({{"name", o.name},
                       {"group", o.group},
                       {"where", o.where},
                       {"placed_correctly", o.placed_correctly},
                       {"misplaced", o.misplaced}});
  }
  return {{"success", s.success},
          {"objects_of_interest", s.objects_of_interest},
          {"placed_correctly", s.placed_correctly},
          {"misplaced", s.misplaced},
          {"objects", objects}};
}

}  // namespace grasp::experiments
