// Message rules of proto/PROTOCOL.md (M01...). Each suite is named after its rule.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/proto/messages.hpp"
#include "proto_test_util.hpp"

#include "proto_harness.hpp"

namespace grasp::proto {
namespace {

using namespace grasp::proto::testing;
using nlohmann::json;

std::vector<std::uint8_t> js(const json& j) { return bytes(j.dump()); }

// ---- fixtures ---------------------------------------------------------------------------

Hello sample_hello() {
  return Hello{kProtocolVersion, Role::kHost, "grasp-host", {"detect", "plan"}, "00112233445566778899aabbccddeeff"};
}

HelloAck sample_hello_ack() {
  return HelloAck{kProtocolVersion,
                  Role::kFirmware,
                  "pi-arm-1",
                  {"effector_cam", "shelf_cam", "gantry"},
                  "ffeeddccbbaa99887766554433221100",
                  "00112233445566778899aabbccddeeff"};
}

FrameMsg sample_frame() {
  FrameMsg f;
  f.camera = CameraId::kShelf;
  f.capture_time_us = 1'700'000'000'123'456;
  f.width = 640;
  f.height = 480;
  f.jpeg = {0xFF, 0xD8, 0xFF, 0xE0, 1, 2, 3, 4, 5, 0xFF, 0xD9};
  return f;
}

DetectionsMsg sample_detections(std::size_t n = 3) {
  DetectionsMsg d;
  d.frame_sequence = 4242;
  d.camera = CameraId::kEffector;
  for (std::size_t i = 0; i < n; ++i) {
    d.detections.push_back(Detection{"blue cup " + std::to_string(i),
                                     Box{0.1 + 0.001 * static_cast<double>(i), 0.25, 0.125, 1.0 / 3.0},
                                     0.87 - 0.001 * static_cast<double>(i)});
  }
  d.goal_similarity = 0.6125;
  d.timings = HostTimings{120, 3400, 41000, 95};
  return d;
}

GoalState sample_goal() { return fuzz::sample_goal(); }  // shared with the fuzz seeds

TaskMsg sample_task() { return TaskMsg{7, sample_goal()}; }

TelemetryMsg sample_telemetry() {
  return TelemetryMsg{"approach", {12.5, -30.25, 90.0, 0.0}, LoopStats{100000, 3, 87.5}};
}

std::vector<Message> all_samples() {
  return {sample_hello(),          sample_hello_ack(),
          sample_frame(),          sample_detections(),
          sample_task(),           sample_telemetry(),
          HeartbeatMsg{123456789}, ErrorMsg{ErrorCode::kUnsupported, "camera 'shelf' not fitted"}};
}

std::string parse_error_of(MessageType type, const std::vector<std::uint8_t>& payload) {
  auto r = parse_message(type, payload);
  EXPECT_FALSE(r.ok()) << std::string(payload.begin(), payload.end());
  return r.ok() ? std::string() : r.error().describe();
}

json as_json(const std::vector<std::uint8_t>& payload) { return json::parse(payload.begin(), payload.end()); }

json detections_json() { return as_json(encode_detections(sample_detections())); }

// ---- M01: round trip --------------------------------------------------------------------

TEST(RuleM01, EveryMessageTypeRoundTripsThroughAFrame) {
  for (bool sign : {false, true}) {
    const auto key = sign ? test_key() : std::vector<std::uint8_t>{};
    Encoder e = make_encoder(key);
    Decoder d = make_decoder(key);
    std::vector<std::uint8_t> stream;
    const auto samples = all_samples();
    for (const Message& m : samples) append(stream, encode_message(e, m));
    ASSERT_EQ(d.feed(stream), stream.size());
    for (const Message& m : samples) {
      auto raw = d.next();
      ASSERT_TRUE(raw && raw->ok());
      EXPECT_EQ(raw->value().header.type, type_of(m));
      EXPECT_EQ(raw->value().authenticated, sign);
      auto back = parse_message(raw->value());
      ASSERT_TRUE(back.ok()) << to_string(type_of(m)) << ": " << back.error().describe();
      EXPECT_TRUE(*back == m) << to_string(type_of(m));
    }
    EXPECT_FALSE(d.next().has_value());
  }
}

TEST(RuleM01, TypeOfFollowsTheMessageTypeCodes) {
  const auto samples = all_samples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(type_of(samples[i])), i + 1);
  }
}

// ---- M02: Frame binary payload ----------------------------------------------------------

TEST(RuleM02, FrameSubHeaderIsSixteenLittleEndianBytesThenTheJpeg) {
  const auto p = encode_frame(sample_frame());
  ASSERT_EQ(p.size(), kFrameSubHeaderSize + sample_frame().jpeg.size());
  EXPECT_EQ(p[0], 1);  // shelf
  EXPECT_EQ(p[1], kFrameFormatJpeg);
  EXPECT_EQ(p[2] | (p[3] << 8), 640);  // width
  EXPECT_EQ(p[4] | (p[5] << 8), 480);  // height
  EXPECT_EQ(p[6] | p[7], 0);           // reserved
  std::uint64_t t = 0;
  for (int i = 7; i >= 0; --i) t = (t << 8) | p[8 + i];
  EXPECT_EQ(t, sample_frame().capture_time_us);
  EXPECT_EQ(p[16], 0xFF);
  EXPECT_EQ(p[17], 0xD8);
}

TEST(RuleM02, FramePayloadIsValidated) {
  const auto good = encode_frame(sample_frame());
  auto with = [&](std::size_t i, std::uint8_t v) {
    auto p = good;
    p[i] = v;
    return p;
  };
  EXPECT_EQ(parse_error_of(MessageType::kFrame, with(0, 2)),
            "invalid_argument: frame.camera: must be 0 (effector) or 1 (shelf), got 2");
  EXPECT_EQ(parse_error_of(MessageType::kFrame, with(1, 1)), "unsupported: frame.format: must be 0 (JPEG), got 1");
  auto zero_w = with(2, 0);
  zero_w[3] = 0;
  EXPECT_EQ(parse_error_of(MessageType::kFrame, zero_w), "invalid_argument: frame.width: must be > 0, got 0");
  auto zero_h = with(4, 0);
  zero_h[5] = 0;
  EXPECT_EQ(parse_error_of(MessageType::kFrame, zero_h), "invalid_argument: frame.height: must be > 0, got 0");
  EXPECT_EQ(parse_error_of(MessageType::kFrame, with(6, 1)), "invalid_argument: frame.reserved: must be 0");
  EXPECT_EQ(parse_error_of(MessageType::kFrame, with(16, 0x00)),
            "invalid_argument: frame.jpeg: must start with the JPEG SOI marker FF D8");
  EXPECT_EQ(
      parse_error_of(MessageType::kFrame, std::vector<std::uint8_t>(good.begin(), good.begin() + 17)).substr(0, 10),
      "truncated:");
  EXPECT_EQ(parse_error_of(MessageType::kFrame, {}).substr(0, 10), "truncated:");
}

TEST(RuleM02, FrameViewAndScatterGatherEncodeAvoidCopies) {
  const FrameMsg f = sample_frame();
  Encoder e = make_encoder();
  std::vector<std::uint8_t> wire;
  ASSERT_TRUE(encode_frame_into(e, f.camera, f.capture_time_us, f.width, f.height, f.jpeg, wire).ok());
  EXPECT_EQ(wire, make_encoder().encode(MessageType::kFrame, encode_frame(f)));
  Decoder d = make_decoder();
  d.feed(wire);
  auto v = d.next_view();
  ASSERT_TRUE(v && v->ok());
  auto fv = parse_frame_view(v->value().payload);
  ASSERT_TRUE(fv.ok());
  EXPECT_EQ(fv->jpeg.data(), v->value().payload.data() + kFrameSubHeaderSize);
  EXPECT_EQ(fv->width, 640);
  EXPECT_EQ(std::vector<std::uint8_t>(fv->jpeg.begin(), fv->jpeg.end()), f.jpeg);
}

// ---- M03: JSON payloads -----------------------------------------------------------------

TEST(RuleM03, InvalidJsonIsBadJson) {
  for (MessageType t : {MessageType::kHello, MessageType::kHelloAck, MessageType::kDetections, MessageType::kTask,
                        MessageType::kTelemetry, MessageType::kHeartbeat, MessageType::kError}) {
    const std::string what(to_string(t));
    EXPECT_EQ(parse_error_of(t, bytes("{\"a\": ")), "bad_json: " + what + ": payload is not valid JSON");
    EXPECT_EQ(parse_error_of(t, bytes("")), "bad_json: " + what + ": payload is not valid JSON");
    EXPECT_EQ(parse_error_of(t, bytes("[1,2]")), "bad_json: " + what + ": payload must be a JSON object");
    EXPECT_EQ(parse_error_of(t, bytes("\"x\"")), "bad_json: " + what + ": payload must be a JSON object");
    EXPECT_EQ(parse_error_of(t, bytes("{\"a\":\"\xff\"}")), "bad_json: " + what + ": payload is not valid JSON");
  }
}

TEST(RuleM03, NestingDeeperThan32IsRejectedBeforeParsing) {
  std::string deep = "{\"a\":" + std::string(40, '[') + std::string(40, ']') + "}";
  EXPECT_EQ(parse_error_of(MessageType::kHeartbeat, bytes(deep)),
            "bad_json: heartbeat: JSON nested deeper than 32 levels");
  // brackets inside strings do not count
  json j = {{"uptime_us", 1}, {"note", std::string(100, '[')}};
  EXPECT_TRUE(parse_heartbeat(js(j)).ok());
}

TEST(RuleM03, UnknownKeysAreIgnored) {
  json j = detections_json();
  j["future_field"] = {1, 2, 3};
  j["detections"][0]["extra"] = "x";
  auto r = parse_detections(js(j));
  ASSERT_TRUE(r.ok()) << r.error().describe();
  EXPECT_EQ(*r, sample_detections());
}

// ---- M04: field errors name the field ---------------------------------------------------

TEST(RuleM04, ViolationsNameTheFieldPath) {
  json j = detections_json();
  for (int i = 0; i < 4; ++i) j["detections"].push_back(j["detections"][0]);
  j["detections"][3]["box"][2] = 1.4;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[3].box[2]: must be in [0,1], got 1.4");

  j = detections_json();
  j.erase("goal_similarity");
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)), "invalid_argument: goal_similarity: missing");
  j = detections_json();
  j["timings_us"]["inference"] = "slow";
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: timings_us.inference: must be an unsigned integer");
  j = detections_json();
  j["detections"][1]["label"] = 5;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)), "invalid_argument: detections[1].label: must be a string");
  j = detections_json();
  j["camera"] = "wrist";
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: camera: must be \"effector\" or \"shelf\", got \"wrist\"");
}

// ---- M05: ranges ------------------------------------------------------------------------

TEST(RuleM05, BoxesLogitsAndSimilarityMustBeInUnitRange) {
  json j = detections_json();
  j["detections"][0]["box"][0] = -0.01;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[0].box[0]: must be in [0,1], got -0.01");
  j = detections_json();
  j["detections"][2]["box"][3] = 2;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[2].box[3]: must be in [0,1], got 2");
  j = detections_json();
  j["detections"][0]["box"] = {0.5, 0.5, 0.1};
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[0].box: must be an array of 4 numbers [cx,cy,w,h]");
  j = detections_json();
  j["detections"][1]["logit"] = 1.5;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[1].logit: must be in [0,1], got 1.5");
  j = detections_json();
  j["goal_similarity"] = -0.5;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: goal_similarity: must be in [0,1], got -0.5");
  // the edges are inside
  j = detections_json();
  j["detections"][0]["box"] = {0, 0, 1, 1};
  j["detections"][0]["logit"] = 0;
  j["goal_similarity"] = 1;
  EXPECT_TRUE(parse_detections(js(j)).ok());
  // numbers JSON cannot hold finitely are rejected
  EXPECT_FALSE(parse_detections(bytes(R"({"frame_sequence":1,"camera":"shelf","detections":[],)"
                                      R"("goal_similarity":1e999,"timings_us":{}})"))
                   .ok());
}

// ---- M06: string and count caps ---------------------------------------------------------

TEST(RuleM06, LabelsAreOneTo128BytesAndAtMost256Detections) {
  json j = detections_json();
  j["detections"][1]["label"] = std::string(129, 'a');
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[1].label: length must be in [1,128], got 129");
  j["detections"][1]["label"] = std::string(128, 'a');
  EXPECT_TRUE(parse_detections(js(j)).ok());
  j["detections"][1]["label"] = "";
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: detections[1].label: length must be in [1,128], got 0");

  EXPECT_TRUE(parse_detections(encode_detections(sample_detections(256))).ok());
  EXPECT_EQ(parse_error_of(MessageType::kDetections, encode_detections(sample_detections(257))),
            "invalid_argument: detections: at most 256 entries, got 257");
}

// ---- M07: integers ----------------------------------------------------------------------

TEST(RuleM07, IntegersAreNonNegativeWholeNumbersThatFitTheirField) {
  json j = detections_json();
  j["frame_sequence"] = -1;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)), "invalid_argument: frame_sequence: must be >= 0, got -1");
  j["frame_sequence"] = 1.5;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: frame_sequence: must be an unsigned integer");
  j["frame_sequence"] = 4294967296ull;
  EXPECT_EQ(parse_error_of(MessageType::kDetections, js(j)),
            "invalid_argument: frame_sequence: must be <= 4294967295, got 4294967296");
  j["frame_sequence"] = 4294967295ull;
  EXPECT_TRUE(parse_detections(js(j)).ok());
  EXPECT_EQ(parse_error_of(MessageType::kHeartbeat, bytes(R"({"uptime_us":true})")),
            "invalid_argument: uptime_us: must be an unsigned integer");
}

// ---- M08: Hello / HelloAck --------------------------------------------------------------

TEST(RuleM08, HandshakeFieldsAreValidated) {
  auto hello = [] { return as_json(encode_hello(sample_hello())); };
  json j = hello();
  EXPECT_EQ(j["role"], "host");
  j["role"] = "robot";
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)),
            "invalid_argument: role: must be \"fw\" or \"host\", got \"robot\"");
  j = hello();
  j["robot_name"] = std::string(65, 'r');
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)),
            "invalid_argument: robot_name: length must be in [1,64], got 65");
  j = hello();
  j["capabilities"] = json::array();
  for (int i = 0; i < 33; ++i) j["capabilities"].push_back("c");
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)), "invalid_argument: capabilities: at most 32 entries, got 33");
  j = hello();
  j["capabilities"][1] = "";
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)),
            "invalid_argument: capabilities[1]: length must be in [1,64], got 0");
  j = hello();
  j["nonce"] = "00112233445566778899AABBCCDDEEFF";
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)), "invalid_argument: nonce: must be lowercase hex");
  j["nonce"] = "0011223344556677889";
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)),
            "invalid_argument: nonce: must have an even number of hex digits");
  j["nonce"] = "00112233";
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)), "invalid_argument: nonce: length must be in [16,64], got 8");
  j = hello();
  j["protocol_version"] = 0;
  EXPECT_EQ(parse_error_of(MessageType::kHello, js(j)), "invalid_argument: protocol_version: must be >= 1, got 0");

  json a = as_json(encode_hello_ack(sample_hello_ack()));
  EXPECT_EQ(a["role"], "fw");
  a.erase("peer_nonce");
  EXPECT_EQ(parse_error_of(MessageType::kHelloAck, js(a)), "invalid_argument: peer_nonce: missing");
}

TEST(RuleM08, NoncesAreFreshLowercaseHex) {
  const std::string a = make_nonce();
  const std::string b = make_nonce();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_NE(a, b);
  Hello h = sample_hello();
  h.nonce = a;
  EXPECT_TRUE(parse_hello(encode_hello(h)).ok());
}

// ---- M09: Task --------------------------------------------------------------------------

TEST(RuleM09, TaskCarriesTheGoalStateThroughGoalJson) {
  const TaskMsg t = sample_task();
  json j = as_json(encode_task(t));
  EXPECT_EQ(j["task_id"], 7);
  EXPECT_EQ(j["goal"], grasp::to_json(t.goal));
  j["goal"] = 5;
  EXPECT_EQ(parse_error_of(MessageType::kTask, js(j)), "invalid_argument: goal: must be an object");
  j = as_json(encode_task(t));
  j["goal"]["groups"][0]["region"]["boxes"][0][2] = 1.7;
  const std::string err = parse_error_of(MessageType::kTask, js(j));
  EXPECT_EQ(err.rfind("invalid_argument: goal: ", 0), 0u) << err;
  EXPECT_NE(err.find("groups[0]"), std::string::npos) << err;
}

// ---- M10: Telemetry ---------------------------------------------------------------------

TEST(RuleM10, TelemetryFieldsAreValidated) {
  auto tel = [] { return as_json(encode_telemetry(sample_telemetry())); };
  json j = tel();
  j["fsm_state"] = "";
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)),
            "invalid_argument: fsm_state: length must be in [1,64], got 0");
  j = tel();
  j["joint_targets"] = json::array();
  for (int i = 0; i < 33; ++i) j["joint_targets"].push_back(1.0);
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)),
            "invalid_argument: joint_targets: at most 32 entries, got 33");
  j = tel();
  j["joint_targets"][2] = nullptr;  // what a NaN encodes to
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)), "invalid_argument: joint_targets[2]: must be a number");
  j = tel();
  j["loop"]["p99_wake_latency_us"] = -1;
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)),
            "invalid_argument: loop.p99_wake_latency_us: must be in [0,inf), got -1");
  j = tel();
  j["loop"].erase("overruns");
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)), "invalid_argument: loop.overruns: missing");
}

TEST(RuleM10, TelemetryTaskProgressIsOptionalAndValidatedWhenPresent) {
  TelemetryMsg t = sample_telemetry();
  t.placed = 3;
  t.has_target = true;
  t.target_group = 1;
  t.target_box = Box{0.5, 0.4, 0.1, 0.2};
  auto back = parse_message(MessageType::kTelemetry, encode_telemetry(t));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(std::get<TelemetryMsg>(*back), t);

  // An older firmware sends neither field: no target, nothing placed.
  json j = as_json(encode_telemetry(t));
  j.erase("placed");
  j.erase("target");
  back = parse_message(MessageType::kTelemetry, js(j));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(std::get<TelemetryMsg>(*back).placed, 0u);
  EXPECT_FALSE(std::get<TelemetryMsg>(*back).has_target);

  j = as_json(encode_telemetry(t));
  j["target"]["group"] = 32;
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)), "invalid_argument: target.group: must be < 32, got 32");
  j = as_json(encode_telemetry(t));
  j["target"]["box"][3] = 1.5;
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)),
            "invalid_argument: target.box[3]: must be in [0,1], got 1.5");
  j = as_json(encode_telemetry(t));
  j["placed"] = -1;
  EXPECT_EQ(parse_error_of(MessageType::kTelemetry, js(j)), "invalid_argument: placed: must be >= 0, got -1");
}

// ---- M11: Heartbeat and Error -----------------------------------------------------------

TEST(RuleM11, HeartbeatAndErrorFieldsAreValidated) {
  EXPECT_EQ(as_json(encode_heartbeat(HeartbeatMsg{5})), json({{"uptime_us", 5}}));
  EXPECT_EQ(parse_error_of(MessageType::kHeartbeat, bytes("{}")), "invalid_argument: uptime_us: missing");
  json e = as_json(encode_error(ErrorMsg{ErrorCode::kBadCrc, "frame 9"}));
  EXPECT_EQ(e, json({{"code", "bad_crc"}, {"message", "frame 9"}}));
  e["code"] = "oops";
  EXPECT_EQ(parse_error_of(MessageType::kError, js(e)), "invalid_argument: code: unknown error code \"oops\"");
  e["code"] = "io";
  e["message"] = std::string(1025, 'm');
  EXPECT_EQ(parse_error_of(MessageType::kError, js(e)),
            "invalid_argument: message: length must be in [0,1024], got 1025");
  e["message"] = "";
  EXPECT_TRUE(parse_error(js(e)).ok());
  for (int i = 0; i <= static_cast<int>(ErrorCode::kInternal); ++i) {
    ErrorCode c{};
    ASSERT_TRUE(parse_error_code(grasp::to_string(static_cast<ErrorCode>(i)), c));
    EXPECT_EQ(static_cast<int>(c), i);
  }
}

TEST(RuleM01, ParseMessageRejectsAnUnknownType) {
  auto r = parse_message(static_cast<MessageType>(0), bytes("{}"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kUnknownType);
}

}  // namespace
}  // namespace grasp::proto
