#pragma once
// Typed messages carried in frames (frame.hpp) and their payload codecs.
// Frame is binary (a 16-byte sub-header, then the JPEG); every other type is a JSON object
// (nlohmann-json). Parsers validate types, ranges, string lengths and counts, and name the
// offending field in the error: "detections[3].box[2]: must be in [0,1], got 1.4".
// Unknown JSON keys are ignored (forward compatible within one protocol version).
// Nothing here throws across the API (except std::bad_alloc). Spec: proto/PROTOCOL.md.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "grasp/proto/frame.hpp"
#include "grasp/proto/goal.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::proto {

// ---- limits (enforced by the parsers; the encoders do not check) -----------------------
inline constexpr std::size_t kMaxNameLength = 64;  // robot name, capability, fsm state, error code
inline constexpr std::size_t kMaxCapabilities = 32;
inline constexpr std::size_t kMinNonceHex = 16;  // nonce: lowercase hex, even length
inline constexpr std::size_t kMaxNonceHex = 64;
using grasp::kMaxLabelLength;  // detection label, bytes (scene.hpp)
inline constexpr std::size_t kMaxDetections = 256;
inline constexpr std::size_t kMaxJointTargets = 32;
inline constexpr std::size_t kMaxErrorMessage = 1024;
inline constexpr std::size_t kFrameSubHeaderSize = 16;
inline constexpr std::uint8_t kFrameFormatJpeg = 0;

enum class Role : std::uint8_t { kFirmware = 0, kHost = 1 };  // JSON "fw" | "host"
std::string_view to_string(Role role) noexcept;

// ---- messages ---------------------------------------------------------------------------
// Hello opens a connection; the peer answers HelloAck echoing the Hello's nonce in
// peer_nonce, so the Hello sender can tell the (signed) answer is fresh.
struct Hello {
  std::uint32_t protocol_version = kProtocolVersion;
  Role role = Role::kHost;
  std::string robot_name;
  std::vector<std::string> capabilities;
  std::string nonce;  // make_nonce(): 32 lowercase hex chars from a CSPRNG
  friend bool operator==(const Hello&, const Hello&) = default;
};

struct HelloAck {
  std::uint32_t protocol_version = kProtocolVersion;
  Role role = Role::kFirmware;
  std::string robot_name;
  std::vector<std::string> capabilities;
  std::string nonce;       // this side's own nonce
  std::string peer_nonce;  // the nonce of the Hello being answered
  friend bool operator==(const HelloAck&, const HelloAck&) = default;
};

// Binary payload: sub-header (16 bytes, little-endian) then the JPEG bytes:
//   0 u8 camera (0 effector, 1 shelf) | 1 u8 format (0 = JPEG) | 2 u16 width | 4 u16 height
//   6 u16 reserved (0) | 8 u64 capture_time_us | 16.. JPEG (starts with FF D8)
struct FrameMsg {
  CameraId camera = CameraId::kEffector;
  std::uint64_t capture_time_us = 0;
  std::uint16_t width = 0;   // pixels, > 0
  std::uint16_t height = 0;  // pixels, > 0
  std::vector<std::uint8_t> jpeg;
  friend bool operator==(const FrameMsg&, const FrameMsg&) = default;
};

// Zero-copy parse result: `jpeg` points into the payload that was parsed.
struct FrameView {
  CameraId camera = CameraId::kEffector;
  std::uint64_t capture_time_us = 0;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  std::span<const std::uint8_t> jpeg;
};

struct HostTimings {
  std::uint64_t receive_us = 0;    // frame fully received
  std::uint64_t decode_us = 0;     // JPEG decode
  std::uint64_t inference_us = 0;  // detector
  std::uint64_t send_us = 0;       // serialization + send
  friend bool operator==(const HostTimings&, const HostTimings&) = default;
};

struct DetectionsMsg {
  std::uint32_t frame_sequence = 0;  // header sequence of the Frame these came from
  CameraId camera = CameraId::kEffector;
  std::vector<Detection> detections;  // box [cx,cy,w,h] each in [0,1], logit in [0,1]
  double goal_similarity = 0.0;       // S in [0,1]
  HostTimings timings;
  friend bool operator==(const DetectionsMsg&, const DetectionsMsg&) = default;
};

struct TaskMsg {
  std::uint32_t task_id = 0;
  GoalState goal;  // JSON via grasp::to_json / grasp::goal_state_from_json (goal.hpp)
  friend bool operator==(const TaskMsg&, const TaskMsg&) = default;
};

struct LoopStats {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  double p99_wake_latency_us = 0.0;  // >= 0
  friend bool operator==(const LoopStats&, const LoopStats&) = default;
};

struct TelemetryMsg {
  std::string fsm_state;              // 1..kMaxNameLength chars, e.g. "approach"
  std::vector<double> joint_targets;  // finite, <= kMaxJointTargets (units: the firmware's, deg)
  LoopStats loop;
  // Task progress, optional on the wire (absent: 0 / no target), so older peers still parse:
  // objects released at a place target this task, and the box the controller is servoing to
  // (effector image, normalized) with its task group index.
  std::uint32_t placed = 0;
  bool has_target = false;
  std::uint8_t target_group = 0;
  Box target_box{};
  friend bool operator==(const TelemetryMsg&, const TelemetryMsg&) = default;
};

struct HeartbeatMsg {
  std::uint64_t uptime_us = 0;
  friend bool operator==(const HeartbeatMsg&, const HeartbeatMsg&) = default;
};

struct ErrorMsg {
  ErrorCode code = ErrorCode::kInternal;  // JSON: to_string(code), e.g. "bad_crc"
  std::string message;                    // <= kMaxErrorMessage bytes
  friend bool operator==(const ErrorMsg&, const ErrorMsg&) = default;
};

using Message = std::variant<Hello, HelloAck, FrameMsg, DetectionsMsg, TaskMsg, TelemetryMsg, HeartbeatMsg, ErrorMsg>;

MessageType type_of(const Message& m) noexcept;

// ---- payload encoders (payload bytes only; frame them with an Encoder) ------------------
std::vector<std::uint8_t> encode_hello(const Hello& m);
std::vector<std::uint8_t> encode_hello_ack(const HelloAck& m);
std::vector<std::uint8_t> encode_frame(const FrameMsg& m);
std::vector<std::uint8_t> encode_detections(const DetectionsMsg& m);
std::vector<std::uint8_t> encode_task(const TaskMsg& m);
std::vector<std::uint8_t> encode_telemetry(const TelemetryMsg& m);
std::vector<std::uint8_t> encode_heartbeat(const HeartbeatMsg& m);
std::vector<std::uint8_t> encode_error(const ErrorMsg& m);
std::vector<std::uint8_t> encode_payload(const Message& m);

// The 16-byte Frame sub-header alone (for scatter-gather framing of a JPEG you already hold).
std::array<std::uint8_t, kFrameSubHeaderSize> encode_frame_subheader(CameraId camera, std::uint64_t capture_time_us,
                                                                     std::uint16_t width,
                                                                     std::uint16_t height) noexcept;

// ---- payload parsers --------------------------------------------------------------------
Result<Hello> parse_hello(std::span<const std::uint8_t> payload);
Result<HelloAck> parse_hello_ack(std::span<const std::uint8_t> payload);
Result<FrameMsg> parse_frame(std::span<const std::uint8_t> payload);
Result<FrameView> parse_frame_view(std::span<const std::uint8_t> payload);
Result<DetectionsMsg> parse_detections(std::span<const std::uint8_t> payload);
Result<TaskMsg> parse_task(std::span<const std::uint8_t> payload);
Result<TelemetryMsg> parse_telemetry(std::span<const std::uint8_t> payload);
Result<HeartbeatMsg> parse_heartbeat(std::span<const std::uint8_t> payload);
Result<ErrorMsg> parse_error(std::span<const std::uint8_t> payload);
Result<Message> parse_message(MessageType type, std::span<const std::uint8_t> payload);
inline Result<Message> parse_message(const RawMessage& raw) { return parse_message(raw.header.type, raw.payload); }

// ---- whole frames -----------------------------------------------------------------------
// Encode a typed message and frame it (consumes one sequence number).
std::vector<std::uint8_t> encode_message(Encoder& encoder, const Message& m);
// Frame a JPEG without copying it into an intermediate payload; `out` reused (see encode_into).
Status encode_frame_into(Encoder& encoder, CameraId camera, std::uint64_t capture_time_us, std::uint16_t width,
                         std::uint16_t height, std::span<const std::uint8_t> jpeg, std::vector<std::uint8_t>& out);

// ---- names ------------------------------------------------------------------------------
// A robot name, capability or FSM state: 1..kMaxNameLength bytes of [A-Za-z0-9._-]. Peers'
// names end up in logs, file names and the web view, so nothing else is allowed (a newline or an
// ESC in a name would forge log lines or terminal output). The parsers check every Hello,
// HelloAck and Telemetry with these; a firmware deriving its name (say, from the hostname)
// checks it with valid_robot_name before using it.
// Errors: kInvalidArgument, "robot_name: byte 3 is 0x0a, allowed are A-Z a-z 0-9 . _ -".
[[nodiscard]] bool is_safe_name_char(char c) noexcept;
Status valid_robot_name(std::string_view name);
Status valid_state_name(std::string_view state);
// The same rule for any other name field; `path` names it in the error ("capabilities[2]").
Status valid_name(std::string_view path, std::string_view name);

// ---- helpers ----------------------------------------------------------------------------
std::string make_nonce();  // 16 random bytes (OpenSSL RAND_bytes) as 32 lowercase hex chars
bool parse_error_code(std::string_view text, ErrorCode& out) noexcept;

}  // namespace grasp::proto
