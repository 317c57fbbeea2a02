#include "grasp/proto/messages.hpp"

#include "grasp/proto/detail/detections_json.hpp"

#include <openssl/rand.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <random>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace grasp::proto {

namespace {

using json = nlohmann::json;

constexpr std::size_t kMaxJsonDepth = 32;

// ---- small helpers ----------------------------------------------------------------------

std::string fmt_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Error invalid(const std::string& path, const std::string& what) {
  return make_error(ErrorCode::kInvalidArgument, path + ": " + what);
}

std::string join(std::string_view path, std::string_view key) {
  std::string out(path);
  if (!out.empty()) out += '.';
  out += key;
  return out;
}

std::string index(std::string_view path, std::size_t i) {
  std::string out(path);
  out += '[';
  out += std::to_string(i);
  out += ']';
  return out;
}

std::vector<std::uint8_t> dump(const json& j) {
  const std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
  return {s.begin(), s.end()};
}

// Bracket depth outside strings; rejects absurd nesting before nlohmann allocates for it.
bool depth_ok(std::span<const std::uint8_t> text) noexcept {
  std::size_t depth = 0;
  bool in_string = false;
  bool escape = false;
  for (std::uint8_t c : text) {
    if (in_string) {
      if (escape)
        escape = false;
      else if (c == '\\')
        escape = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return false;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return true;
}

Result<json> parse_object(std::span<const std::uint8_t> payload, std::string_view what) {
  if (!depth_ok(payload)) {
    return make_error(ErrorCode::kBadJson,
                      std::string(what) + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
  json j = json::parse(payload.begin(), payload.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return make_error(ErrorCode::kBadJson, std::string(what) + ": payload is not valid JSON");
  if (!j.is_object()) return make_error(ErrorCode::kBadJson, std::string(what) + ": payload must be a JSON object");
  return j;
}

const json* find(const json& obj, std::string_view key) {
  auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

Status get_object(const json& obj, std::string_view path, std::string_view key, const json*& out) {
  const std::string p = join(path, key);
  out = find(obj, key);
  if (out == nullptr) return invalid(p, "missing");
  if (!out->is_object()) return invalid(p, "must be an object");
  return {};
}

Status get_array(const json& obj, std::string_view path, std::string_view key, std::size_t max_size, const json*& out) {
  const std::string p = join(path, key);
  out = find(obj, key);
  if (out == nullptr) return invalid(p, "missing");
  if (!out->is_array()) return invalid(p, "must be an array");
  if (out->size() > max_size) {
    return invalid(p, "at most " + std::to_string(max_size) + " entries, got " + std::to_string(out->size()));
  }
  return {};
}

Status check_string(const json& v, const std::string& p, std::size_t min_len, std::size_t max_len, std::string& out) {
  if (!v.is_string()) return invalid(p, "must be a string");
  const auto& s = v.get_ref<const std::string&>();
  if (s.size() < min_len || s.size() > max_len) {
    return invalid(p, "length must be in [" + std::to_string(min_len) + "," + std::to_string(max_len) + "], got " +
                          std::to_string(s.size()));
  }
  out = s;
  return {};
}

Status get_string(const json& obj, std::string_view path, std::string_view key, std::size_t min_len,
                  std::size_t max_len, std::string& out) {
  const json* v = find(obj, key);
  if (v == nullptr) return invalid(join(path, key), "missing");
  return check_string(*v, join(path, key), min_len, max_len, out);
}

template <typename U>
Status get_unsigned(const json& obj, std::string_view path, std::string_view key, U& out) {
  const std::string p = join(path, key);
  const json* v = find(obj, key);
  if (v == nullptr) return invalid(p, "missing");
  if (!v->is_number_unsigned()) {
    if (v->is_number_integer()) return invalid(p, "must be >= 0, got " + std::to_string(v->get<std::int64_t>()));
    return invalid(p, "must be an unsigned integer");
  }
  const auto raw = v->get<std::uint64_t>();
  if (raw > std::numeric_limits<U>::max()) {
    return invalid(p, "must be <= " + std::to_string(std::numeric_limits<U>::max()) + ", got " + std::to_string(raw));
  }
  out = static_cast<U>(raw);
  return {};
}

Status check_number(const json& v, const std::string& p, double lo, double hi, double& out) {
  if (!v.is_number()) return invalid(p, "must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) return invalid(p, "must be finite");
  if (d < lo || d > hi) {
    const std::string hi_s = hi == std::numeric_limits<double>::max() ? "inf)" : fmt_double(hi) + "]";
    return invalid(p, "must be in [" + fmt_double(lo) + "," + hi_s + ", got " + fmt_double(d));
  }
  out = d;
  return {};
}

Status get_number(const json& obj, std::string_view path, std::string_view key, double lo, double hi, double& out) {
  const json* v = find(obj, key);
  if (v == nullptr) return invalid(join(path, key), "missing");
  return check_number(*v, join(path, key), lo, hi, out);
}

Status get_camera(const json& obj, std::string_view path, CameraId& out) {
  std::string s;
  if (Status st = get_string(obj, path, "camera", 1, kMaxNameLength, s); !st) return st;
  if (!parse_camera_id(s, out))
    return invalid(join(path, "camera"), "must be \"effector\" or \"shelf\", got \"" + s + "\"");
  return {};
}

Status get_role(const json& obj, Role& out) {
  std::string s;
  if (Status st = get_string(obj, "", "role", 1, kMaxNameLength, s); !st) return st;
  if (s == "fw")
    out = Role::kFirmware;
  else if (s == "host")
    out = Role::kHost;
  else
    return invalid("role", "must be \"fw\" or \"host\", got \"" + s + "\"");
  return {};
}

Status get_nonce(const json& obj, std::string_view key, std::string& out) {
  if (Status st = get_string(obj, "", key, kMinNonceHex, kMaxNonceHex, out); !st) return st;
  if (out.size() % 2 != 0) return invalid(std::string(key), "must have an even number of hex digits");
  for (char c : out) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return invalid(std::string(key), "must be lowercase hex");
  }
  return {};
}

// Runs a parser body, turning any exception (there should be none) into an error value.
template <typename T, typename F>
Result<T> guarded(std::string_view what, F&& body) noexcept {
  try {
    return body();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kInternal, std::string(what) + ": " + e.what());
  } catch (...) {
    return make_error(ErrorCode::kInternal, std::string(what) + ": unknown exception");
  }
}

#define GRASP_TRY(expr)            \
  do {                             \
    if (Status _s = (expr); !_s) { \
      return _s.error();           \
    }                              \
  } while (0)

// ---- handshake --------------------------------------------------------------------------

template <typename M>
json handshake_json(const M& m) {
  json j;
  j["protocol_version"] = m.protocol_version;
  j["role"] = std::string(to_string(m.role));
  j["robot_name"] = m.robot_name;
  j["capabilities"] = m.capabilities;
  j["nonce"] = m.nonce;
  return j;
}

template <typename M>
Status parse_handshake(const json& j, M& m) {
  GRASP_TRY(get_unsigned(j, "", "protocol_version", m.protocol_version));
  if (m.protocol_version == 0) return invalid("protocol_version", "must be >= 1, got 0");
  GRASP_TRY(get_role(j, m.role));
  GRASP_TRY(get_string(j, "", "robot_name", 1, kMaxNameLength, m.robot_name));
  GRASP_TRY(valid_robot_name(m.robot_name));
  const json* caps = nullptr;
  GRASP_TRY(get_array(j, "", "capabilities", kMaxCapabilities, caps));
  m.capabilities.clear();
  for (std::size_t i = 0; i < caps->size(); ++i) {
    std::string c;
    GRASP_TRY(check_string((*caps)[i], index("capabilities", i), 1, kMaxNameLength, c));
    GRASP_TRY(valid_name(index("capabilities", i), c));
    m.capabilities.push_back(std::move(c));
  }
  GRASP_TRY(get_nonce(j, "nonce", m.nonce));
  return {};
}

}  // namespace

// ---- enums and helpers ------------------------------------------------------------------

std::string_view to_string(Role role) noexcept {
  switch (role) {
    case Role::kFirmware:
      return "fw";
    case Role::kHost:
      return "host";
  }
  return "unknown";
}

bool parse_error_code(std::string_view text, ErrorCode& out) noexcept {
  for (int i = 0; i <= static_cast<int>(ErrorCode::kInternal); ++i) {
    const auto c = static_cast<ErrorCode>(i);
    if (to_string(c) == text) {
      out = c;
      return true;
    }
  }
  return false;
}

std::string make_nonce() {
  std::uint8_t raw[16];
  if (RAND_bytes(raw, sizeof raw) != 1) {
    std::random_device rd;
    for (auto& b : raw) b = static_cast<std::uint8_t>(rd());
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(32);
  for (std::uint8_t b : raw) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

MessageType type_of(const Message& m) noexcept {
  // The variant's alternatives are in MessageType order, starting at kHello = 1.
  return static_cast<MessageType>(m.index() + 1);
}
static_assert(std::is_same_v<std::variant_alternative_t<0, Message>, Hello>);
static_assert(std::is_same_v<std::variant_alternative_t<7, Message>, ErrorMsg>);
static_assert(std::variant_size_v<Message> == kMaxMessageType);

// ---- encoders ---------------------------------------------------------------------------

std::vector<std::uint8_t> encode_hello(const Hello& m) { return dump(handshake_json(m)); }

std::vector<std::uint8_t> encode_hello_ack(const HelloAck& m) {
  json j = handshake_json(m);
  j["peer_nonce"] = m.peer_nonce;
  return dump(j);
}

std::array<std::uint8_t, kFrameSubHeaderSize> encode_frame_subheader(CameraId camera, std::uint64_t capture_time_us,
                                                                     std::uint16_t width,
                                                                     std::uint16_t height) noexcept {
  std::array<std::uint8_t, kFrameSubHeaderSize> h{};
  h[0] = static_cast<std::uint8_t>(camera);
  h[1] = kFrameFormatJpeg;
  h[2] = static_cast<std::uint8_t>(width);
  h[3] = static_cast<std::uint8_t>(width >> 8);
  h[4] = static_cast<std::uint8_t>(height);
  h[5] = static_cast<std::uint8_t>(height >> 8);
  for (int i = 0; i < 8; ++i) h[8 + i] = static_cast<std::uint8_t>(capture_time_us >> (8 * i));
  return h;
}

std::vector<std::uint8_t> encode_frame(const FrameMsg& m) {
  const auto sub = encode_frame_subheader(m.camera, m.capture_time_us, m.width, m.height);
  std::vector<std::uint8_t> out(sub.size() + m.jpeg.size());
  std::memcpy(out.data(), sub.data(), sub.size());
  if (!m.jpeg.empty()) std::memcpy(out.data() + sub.size(), m.jpeg.data(), m.jpeg.size());
  return out;
}

std::vector<std::uint8_t> encode_detections(const DetectionsMsg& m) { return detail::encode_detections_fast(m); }

// The reference encoder (nlohmann DOM); encode_detections writes the same bytes without the DOM.
std::vector<std::uint8_t> detail::encode_detections_dom(const DetectionsMsg& m) {
  json dets = json::array();
  for (const Detection& d : m.detections) {
    dets.push_back({{"label", d.label}, {"box", {d.box.cx, d.box.cy, d.box.w, d.box.h}}, {"logit", d.logit}});
  }
  json j;
  j["frame_sequence"] = m.frame_sequence;
  j["camera"] = std::string(to_string(m.camera));
  j["detections"] = std::move(dets);
  j["goal_similarity"] = m.goal_similarity;
  j["timings_us"] = {{"receive", m.timings.receive_us},
                     {"decode", m.timings.decode_us},
                     {"inference", m.timings.inference_us},
                     {"send", m.timings.send_us}};
  return dump(j);
}

std::vector<std::uint8_t> encode_task(const TaskMsg& m) {
  json j;
  j["task_id"] = m.task_id;
  j["goal"] = grasp::to_json(m.goal);
  return dump(j);
}

std::vector<std::uint8_t> encode_telemetry(const TelemetryMsg& m) {
  json j;
  j["fsm_state"] = m.fsm_state;
  j["joint_targets"] = m.joint_targets;
  j["loop"] = {
      {"ticks", m.loop.ticks}, {"overruns", m.loop.overruns}, {"p99_wake_latency_us", m.loop.p99_wake_latency_us}};
  j["placed"] = m.placed;
  if (m.has_target) {
    j["target"] = {{"group", m.target_group},
                   {"box", {m.target_box.cx, m.target_box.cy, m.target_box.w, m.target_box.h}}};
  }
  return dump(j);
}

std::vector<std::uint8_t> encode_heartbeat(const HeartbeatMsg& m) {
  json j;
  j["uptime_us"] = m.uptime_us;
  return dump(j);
}

std::vector<std::uint8_t> encode_error(const ErrorMsg& m) {
  json j;
  j["code"] = std::string(grasp::to_string(m.code));
  j["message"] = m.message;
  return dump(j);
}

std::vector<std::uint8_t> encode_payload(const Message& m) {
  struct Visitor {
    std::vector<std::uint8_t> operator()(const Hello& x) const { return encode_hello(x); }
    std::vector<std::uint8_t> operator()(const HelloAck& x) const { return encode_hello_ack(x); }
    std::vector<std::uint8_t> operator()(const FrameMsg& x) const { return encode_frame(x); }
    std::vector<std::uint8_t> operator()(const DetectionsMsg& x) const { return encode_detections(x); }
    std::vector<std::uint8_t> operator()(const TaskMsg& x) const { return encode_task(x); }
    std::vector<std::uint8_t> operator()(const TelemetryMsg& x) const { return encode_telemetry(x); }
    std::vector<std::uint8_t> operator()(const HeartbeatMsg& x) const { return encode_heartbeat(x); }
    std::vector<std::uint8_t> operator()(const ErrorMsg& x) const { return encode_error(x); }
  };
  return std::visit(Visitor{}, m);
}

std::vector<std::uint8_t> encode_message(Encoder& encoder, const Message& m) {
  const auto payload = encode_payload(m);
  return encoder.encode(type_of(m), payload);
}

Status encode_frame_into(Encoder& encoder, CameraId camera, std::uint64_t capture_time_us, std::uint16_t width,
                         std::uint16_t height, std::span<const std::uint8_t> jpeg, std::vector<std::uint8_t>& out) {
  const auto sub = encode_frame_subheader(camera, capture_time_us, width, height);
  const std::span<const std::uint8_t> parts[2] = {sub, jpeg};
  return encoder.encode_into(MessageType::kFrame, std::span<const std::span<const std::uint8_t>>(parts), out);
}

// ---- parsers ----------------------------------------------------------------------------

Result<Hello> parse_hello(std::span<const std::uint8_t> payload) {
  return guarded<Hello>("hello", [&]() -> Result<Hello> {
    auto j = parse_object(payload, "hello");
    if (!j) return j.error();
    Hello m;
    GRASP_TRY(parse_handshake(*j, m));
    return m;
  });
}

Result<HelloAck> parse_hello_ack(std::span<const std::uint8_t> payload) {
  return guarded<HelloAck>("hello_ack", [&]() -> Result<HelloAck> {
    auto j = parse_object(payload, "hello_ack");
    if (!j) return j.error();
    HelloAck m;
    GRASP_TRY(parse_handshake(*j, m));
    GRASP_TRY(get_nonce(*j, "peer_nonce", m.peer_nonce));
    return m;
  });
}

Result<FrameView> parse_frame_view(std::span<const std::uint8_t> payload) {
  if (payload.size() < kFrameSubHeaderSize + 2) {
    return make_error(ErrorCode::kTruncated, "frame: payload of " + std::to_string(payload.size()) +
                                                 " bytes is shorter than the 16-byte sub-header plus a JPEG marker");
  }
  const std::uint8_t* p = payload.data();
  FrameView v;
  if (p[0] > 1) return invalid("frame.camera", "must be 0 (effector) or 1 (shelf), got " + std::to_string(p[0]));
  v.camera = static_cast<CameraId>(p[0]);
  if (p[1] != kFrameFormatJpeg) {
    return make_error(ErrorCode::kUnsupported, "frame.format: must be 0 (JPEG), got " + std::to_string(p[1]));
  }
  v.width = static_cast<std::uint16_t>(p[2] | (p[3] << 8));
  v.height = static_cast<std::uint16_t>(p[4] | (p[5] << 8));
  if (v.width == 0) return invalid("frame.width", "must be > 0, got 0");
  if (v.height == 0) return invalid("frame.height", "must be > 0, got 0");
  if (p[6] != 0 || p[7] != 0) return invalid("frame.reserved", "must be 0");
  for (int i = 7; i >= 0; --i) v.capture_time_us = (v.capture_time_us << 8) | p[8 + i];
  v.jpeg = payload.subspan(kFrameSubHeaderSize);
  if (v.jpeg[0] != 0xFF || v.jpeg[1] != 0xD8) return invalid("frame.jpeg", "must start with the JPEG SOI marker FF D8");
  return v;
}

Result<FrameMsg> parse_frame(std::span<const std::uint8_t> payload) {
  return guarded<FrameMsg>("frame", [&]() -> Result<FrameMsg> {
    auto v = parse_frame_view(payload);
    if (!v) return v.error();
    return FrameMsg{v->camera, v->capture_time_us, v->width, v->height,
                    std::vector<std::uint8_t>(v->jpeg.begin(), v->jpeg.end())};
  });
}

Result<DetectionsMsg> parse_detections(std::span<const std::uint8_t> payload) {
  DetectionsMsg fast;
  if (detail::parse_detections_fast(payload, fast)) return fast;
  return detail::parse_detections_dom(payload);  // declined: the DOM parser decides and explains
}

namespace {

// `path`.box: an array of 4 numbers in [0, 1], [cx, cy, w, h].
Status get_box(const json& obj, std::string_view path, Box& out) {
  const std::string bp = join(path, "box");
  const json* box = find(obj, "box");
  if (box == nullptr) return invalid(bp, "missing");
  if (!box->is_array() || box->size() != 4) return invalid(bp, "must be an array of 4 numbers [cx,cy,w,h]");
  double* fields[4] = {&out.cx, &out.cy, &out.w, &out.h};
  for (std::size_t k = 0; k < 4; ++k) GRASP_TRY(check_number((*box)[k], index(bp, k), 0.0, 1.0, *fields[k]));
  return {};
}

Status get_detection(const json& dj, const std::string& p, Detection& d) {
  if (!dj.is_object()) return invalid(p, "must be an object");
  GRASP_TRY(get_string(dj, p, "label", 1, kMaxLabelLength, d.label));
  GRASP_TRY(get_box(dj, p, d.box));
  GRASP_TRY(get_number(dj, p, "logit", 0.0, 1.0, d.logit));
  return {};
}

Status get_host_timings(const json& j, HostTimings& out) {
  const json* t = nullptr;
  GRASP_TRY(get_object(j, "", "timings_us", t));
  GRASP_TRY(get_unsigned(*t, "timings_us", "receive", out.receive_us));
  GRASP_TRY(get_unsigned(*t, "timings_us", "decode", out.decode_us));
  GRASP_TRY(get_unsigned(*t, "timings_us", "inference", out.inference_us));
  GRASP_TRY(get_unsigned(*t, "timings_us", "send", out.send_us));
  return {};
}

}  // namespace

// The reference parser (nlohmann DOM): every rule and error message of the Detections payload.
Result<DetectionsMsg> detail::parse_detections_dom(std::span<const std::uint8_t> payload) {
  return guarded<DetectionsMsg>("detections", [&]() -> Result<DetectionsMsg> {
    auto parsed = parse_object(payload, "detections");
    if (!parsed) return parsed.error();
    const json& j = *parsed;
    DetectionsMsg m;
    GRASP_TRY(get_unsigned(j, "", "frame_sequence", m.frame_sequence));
    GRASP_TRY(get_camera(j, "", m.camera));
    const json* dets = nullptr;
    GRASP_TRY(get_array(j, "", "detections", kMaxDetections, dets));
    m.detections.reserve(dets->size());
    for (std::size_t i = 0; i < dets->size(); ++i) {
      Detection d;
      GRASP_TRY(get_detection((*dets)[i], index("detections", i), d));
      m.detections.push_back(std::move(d));
    }
    GRASP_TRY(get_number(j, "", "goal_similarity", 0.0, 1.0, m.goal_similarity));
    GRASP_TRY(get_host_timings(j, m.timings));
    return m;
  });
}

Result<TaskMsg> parse_task(std::span<const std::uint8_t> payload) {
  return guarded<TaskMsg>("task", [&]() -> Result<TaskMsg> {
    auto parsed = parse_object(payload, "task");
    if (!parsed) return parsed.error();
    const json& j = *parsed;
    TaskMsg m;
    GRASP_TRY(get_unsigned(j, "", "task_id", m.task_id));
    const json* goal = nullptr;
    GRASP_TRY(get_object(j, "", "goal", goal));
    auto g = grasp::goal_state_from_json(*goal);
    if (!g) return make_error(g.error().code, "goal: " + g.error().message);
    m.goal = std::move(g).value();
    return m;
  });
}

namespace {

Status get_loop_stats(const json& j, LoopStats& out) {
  const json* loop = nullptr;
  GRASP_TRY(get_object(j, "", "loop", loop));
  GRASP_TRY(get_unsigned(*loop, "loop", "ticks", out.ticks));
  GRASP_TRY(get_unsigned(*loop, "loop", "overruns", out.overruns));
  GRASP_TRY(get_number(*loop, "loop", "p99_wake_latency_us", 0.0, std::numeric_limits<double>::max(),
                       out.p99_wake_latency_us));
  return {};
}

// The optional "target" object: its group and box.
Status get_target(const json& j, TelemetryMsg& m) {
  const json* t = nullptr;
  GRASP_TRY(get_object(j, "", "target", t));
  GRASP_TRY(get_unsigned(*t, "target", "group", m.target_group));
  if (m.target_group >= kMaxGroups) {
    return invalid("target.group",
                   "must be < " + std::to_string(kMaxGroups) + ", got " + std::to_string(m.target_group));
  }
  GRASP_TRY(get_box(*t, "target", m.target_box));
  m.has_target = true;
  return {};
}

}  // namespace

Result<TelemetryMsg> parse_telemetry(std::span<const std::uint8_t> payload) {
  return guarded<TelemetryMsg>("telemetry", [&]() -> Result<TelemetryMsg> {
    auto parsed = parse_object(payload, "telemetry");
    if (!parsed) return parsed.error();
    const json& j = *parsed;
    TelemetryMsg m;
    GRASP_TRY(get_string(j, "", "fsm_state", 1, kMaxNameLength, m.fsm_state));
    GRASP_TRY(valid_state_name(m.fsm_state));
    const json* jt = nullptr;
    GRASP_TRY(get_array(j, "", "joint_targets", kMaxJointTargets, jt));
    m.joint_targets.resize(jt->size());
    constexpr double kBig = std::numeric_limits<double>::max();
    for (std::size_t i = 0; i < jt->size(); ++i) {
      GRASP_TRY(check_number((*jt)[i], index("joint_targets", i), -kBig, kBig, m.joint_targets[i]));
    }
    GRASP_TRY(get_loop_stats(j, m.loop));
    if (find(j, "placed") != nullptr) GRASP_TRY(get_unsigned(j, "", "placed", m.placed));
    if (find(j, "target") != nullptr) GRASP_TRY(get_target(j, m));
    return m;
  });
}

Result<HeartbeatMsg> parse_heartbeat(std::span<const std::uint8_t> payload) {
  return guarded<HeartbeatMsg>("heartbeat", [&]() -> Result<HeartbeatMsg> {
    auto parsed = parse_object(payload, "heartbeat");
    if (!parsed) return parsed.error();
    HeartbeatMsg m;
    GRASP_TRY(get_unsigned(*parsed, "", "uptime_us", m.uptime_us));
    return m;
  });
}

Result<ErrorMsg> parse_error(std::span<const std::uint8_t> payload) {
  return guarded<ErrorMsg>("error", [&]() -> Result<ErrorMsg> {
    auto parsed = parse_object(payload, "error");
    if (!parsed) return parsed.error();
    ErrorMsg m;
    std::string code;
    GRASP_TRY(get_string(*parsed, "", "code", 1, kMaxNameLength, code));
    if (!parse_error_code(code, m.code)) return invalid("code", "unknown error code \"" + code + "\"");
    GRASP_TRY(get_string(*parsed, "", "message", 0, kMaxErrorMessage, m.message));
    return m;
  });
}

Result<Message> parse_message(MessageType type, std::span<const std::uint8_t> payload) {
  auto lift = [](auto r) -> Result<Message> {
    if (!r) return r.error();
    return Message(std::move(r).value());
  };
  switch (type) {
    case MessageType::kHello:
      return lift(parse_hello(payload));
    case MessageType::kHelloAck:
      return lift(parse_hello_ack(payload));
    case MessageType::kFrame:
      return lift(parse_frame(payload));
    case MessageType::kDetections:
      return lift(parse_detections(payload));
    case MessageType::kTask:
      return lift(parse_task(payload));
    case MessageType::kTelemetry:
      return lift(parse_telemetry(payload));
    case MessageType::kHeartbeat:
      return lift(parse_heartbeat(payload));
    case MessageType::kError:
      return lift(parse_error(payload));
  }
  return make_error(ErrorCode::kUnknownType,
                    "type: unknown message type " + std::to_string(static_cast<unsigned>(type)));
}

}  // namespace grasp::proto
