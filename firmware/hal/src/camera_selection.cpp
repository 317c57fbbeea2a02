#include "grasp/hal/camera_selection.hpp"

#include <algorithm>

namespace grasp::hal {

std::string_view to_string(CameraLocation location) noexcept {
  switch (location) {
    case CameraLocation::kFront:
      return "front";
    case CameraLocation::kBack:
      return "back";
    case CameraLocation::kExternal:
      return "external";
  }
  return "external";
}

bool parse_camera_location(std::string_view text, CameraLocation& out) noexcept {
  for (const auto l : {CameraLocation::kFront, CameraLocation::kBack, CameraLocation::kExternal}) {
    if (text == to_string(l)) {
      out = l;
      return true;
    }
  }
  return false;
}

std::string describe(const CameraSelector& s) {
  std::string out;
  auto add = [&out](const std::string& part) { out += (out.empty() ? "" : ", ") + part; };
  if (!s.id.empty()) add("id '" + s.id + "'");
  if (!s.model.empty()) add("model '" + s.model + "'");
  if (s.location) add("location " + std::string(to_string(*s.location)));
  if (s.index >= 0) add("index " + std::to_string(s.index));
  return out.empty() ? "any camera" : out;
}

std::string describe(const CameraDescriptor& c) {
  return "id '" + c.id + "' (model '" + c.model + "', location " +
         (c.location ? std::string(to_string(*c.location)) : std::string("unknown")) + ")";
}

namespace {

bool matches_properties(const CameraSelector& s, const CameraDescriptor& c) {
  return (s.id.empty() || s.id == c.id) && (s.model.empty() || s.model == c.model) &&
         (!s.location || s.location == c.location);
}

// The indices into `present` the selector matches, in the manager's order (index applied last).
std::vector<std::size_t> matches(const CameraSelector& s, const std::vector<CameraDescriptor>& present) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < present.size(); ++i) {
    if (matches_properties(s, present[i])) out.push_back(i);
  }
  if (s.index < 0) return out;
  if (static_cast<std::size_t>(s.index) >= out.size()) return {};
  return {out[static_cast<std::size_t>(s.index)]};
}

// "[i] " (appended piecewise: GCC 12 warns falsely, -Wrestrict, on "[" + std::to_string(i)).
void append_index(std::string& out, std::size_t i) {
  out += '[';
  out += std::to_string(i);
  out += "] ";
}

std::string list_present(const std::vector<CameraDescriptor>& present) {
  if (present.empty()) return "no camera is present";
  std::string out = "present: ";
  for (std::size_t i = 0; i < present.size(); ++i) {
    if (i > 0) out += ", ";
    append_index(out, i);
    out += describe(present[i]);
  }
  return out;
}

std::string list_some(const std::vector<CameraDescriptor>& present, const std::vector<std::size_t>& which) {
  std::string out;
  for (const std::size_t i : which) {
    if (!out.empty()) out += ", ";
    append_index(out, i);
    out += present[i].id;
  }
  return out;
}

constexpr const char* kHowToChoose = "; set camera_id, camera_model, camera_location or camera_index";

// Steps 1 to 3 for request r, given every request's matches and the unique picks of step 2.
Result<std::size_t> resolve_one(const std::vector<CameraDescriptor>& present,
                                const std::vector<CameraRequest>& requests,
                                const std::vector<std::vector<std::size_t>>& found,
                                const std::vector<std::optional<std::size_t>>& pick, std::size_t r) {
  if (pick[r]) return *pick[r];
  std::string msg = requests[r].name;
  msg += ": ";
  if (found[r].empty()) {
    msg += "no camera matches ";
    msg += describe(requests[r].selector);
    msg += "; ";
    msg += list_present(present);
    return make_error(ErrorCode::kNotFound, std::move(msg));
  }
  std::vector<std::size_t> left;
  for (const std::size_t c : found[r]) {
    bool taken = false;
    for (std::size_t o = 0; o < requests.size(); ++o) taken = taken || (o != r && pick[o] == c);
    if (!taken) left.push_back(c);
  }
  if (left.size() == 1) return left.front();
  msg += describe(requests[r].selector);
  msg += left.empty() ? " matches only cameras other cameras select (" : " is ambiguous: matches ";
  msg += list_some(present, found[r]);
  if (left.empty()) msg += ')';
  msg += kHowToChoose;
  return make_error(ErrorCode::kInvalidArgument, std::move(msg));
}

// Step 4 over the final picks: both of a pair on one device are refused, so it stays unused.
std::vector<Result<std::size_t>> refuse_shared(const std::vector<CameraDescriptor>& present,
                                               const std::vector<CameraRequest>& requests,
                                               const std::vector<Result<std::size_t>>& out) {
  std::vector<Result<std::size_t>> checked = out;
  for (std::size_t r = 0; r < requests.size(); ++r) {
    if (!out[r]) continue;
    for (std::size_t o = 0; o < requests.size(); ++o) {
      if (o == r || !out[o] || *out[o] != *out[r]) continue;
      std::string msg = requests[r].name;
      msg += ": resolves to the same device as ";
      msg += requests[o].name;
      msg += ", ";
      msg += describe(present[*out[r]]);
      msg += kHowToChoose;
      checked[r] = make_error(ErrorCode::kInvalidArgument, std::move(msg));
      break;
    }
  }
  return checked;
}

}  // namespace

std::vector<Result<std::size_t>> resolve_cameras(const std::vector<CameraDescriptor>& present,
                                                 const std::vector<CameraRequest>& requests) {
  std::vector<std::vector<std::size_t>> found;
  found.reserve(requests.size());
  for (const auto& r : requests) found.push_back(matches(r.selector, present));
  std::vector<std::optional<std::size_t>> pick(requests.size());
  for (std::size_t r = 0; r < requests.size(); ++r) {
    if (found[r].size() == 1) pick[r] = found[r].front();
  }
  std::vector<Result<std::size_t>> out;
  out.reserve(requests.size());
  for (std::size_t r = 0; r < requests.size(); ++r) out.push_back(resolve_one(present, requests, found, pick, r));
  return refuse_shared(present, requests, out);
}

Status check_distinct_selectors(const std::vector<CameraRequest>& requests) {
  for (std::size_t r = 1; r < requests.size(); ++r) {
    for (std::size_t o = 0; o < r; ++o) {
      const auto& a = requests[r].selector;
      const auto& b = requests[o].selector;
      if (a == b || (!a.id.empty() && a.id == b.id)) {
        return make_error(ErrorCode::kInvalidArgument, requests[r].name + ": selects the same camera as " +
                                                           requests[o].name + " (" + describe(a) + ")" + kHowToChoose);
      }
    }
  }
  return {};
}

}  // namespace grasp::hal
