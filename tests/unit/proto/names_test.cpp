// PROTOCOL.md M12 (safe names) and M09's label limit on a Task's queries.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grasp/proto/messages.hpp"
#include "proto_harness.hpp"
#include "proto_test_util.hpp"

namespace grasp::proto {
namespace {

using namespace grasp::proto::testing;
using nlohmann::json;

json as_json(const std::vector<std::uint8_t>& payload) { return json::parse(payload.begin(), payload.end()); }
std::vector<std::uint8_t> js(const json& j) { return bytes(j.dump()); }

std::string error_of(MessageType type, const json& j) {
  auto r = parse_message(type, js(j));
  EXPECT_FALSE(r.ok()) << j.dump();
  return r.ok() ? std::string() : r.error().describe();
}

Hello hello_named(std::string name) {
  return Hello{kProtocolVersion, Role::kFirmware, std::move(name), {"frames.jpeg"}, "00112233445566778899aabbccddeeff"};
}

TEST(RuleM12, SafeNamesAreAccepted) {
  EXPECT_TRUE(valid_robot_name("pi-arm_1.lab").ok());
  EXPECT_TRUE(valid_robot_name(std::string(kMaxNameLength, 'a')).ok());
  EXPECT_TRUE(valid_state_name("SEARCH").ok());
  EXPECT_TRUE(parse_hello(encode_hello(hello_named("raspberrypi"))).ok());
}

TEST(RuleM12, RobotNameWithANewlineIsRefusedWithoutEchoingIt) {
  const Status s = valid_robot_name("arm\nINFO fake line");
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.error().message, "robot_name: byte 3 is 0x0a, allowed are A-Z a-z 0-9 . _ -");
}

TEST(RuleM12, EmptyOrOverlongOrSpacedNamesAreRefused) {
  EXPECT_EQ(valid_robot_name("").error().message, "robot_name: length must be in [1,64], got 0");
  EXPECT_EQ(valid_robot_name(std::string(65, 'a')).error().message, "robot_name: length must be in [1,64], got 65");
  EXPECT_EQ(valid_robot_name("my robot").error().message, "robot_name: byte 2 is 0x20, allowed are A-Z a-z 0-9 . _ -");
  EXPECT_EQ(valid_robot_name("caf\xc3\xa9").error().message,
            "robot_name: byte 3 is 0xc3, allowed are A-Z a-z 0-9 . _ -");
}

TEST(RuleM12, HelloAndHelloAckWithAnEscInTheNameAreRefused) {
  json j = as_json(encode_hello(hello_named("arm")));
  j["robot_name"] = "arm\x1b[2J";
  EXPECT_EQ(error_of(MessageType::kHello, j),
            "invalid_argument: robot_name: byte 3 is 0x1b, allowed are A-Z a-z 0-9 . _ -");
  HelloAck ack{kProtocolVersion,
               Role::kFirmware,
               "arm",
               {},
               "ffeeddccbbaa99887766554433221100",
               "00112233445566778899aabbccddeeff"};
  json a = as_json(encode_hello_ack(ack));
  a["robot_name"] = "arm\r";
  EXPECT_EQ(error_of(MessageType::kHelloAck, a),
            "invalid_argument: robot_name: byte 3 is 0x0d, allowed are A-Z a-z 0-9 . _ -");
}

TEST(RuleM12, CapabilityWithAControlByteIsRefused) {
  json j = as_json(encode_hello(hello_named("arm")));
  j["capabilities"] = json::array({"tasks", "frames\n"});
  EXPECT_EQ(error_of(MessageType::kHello, j),
            "invalid_argument: capabilities[1]: byte 6 is 0x0a, allowed are A-Z a-z 0-9 . _ -");
}

TEST(RuleM12, TelemetryStateOutsideTheSafeSetIsRefused) {
  TelemetryMsg t;
  t.fsm_state = "SEARCH";
  json j = as_json(encode_telemetry(t));
  ASSERT_TRUE(parse_telemetry(js(j)).ok());
  j["fsm_state"] = "SEARCH\nERROR robot 'other' lost";
  EXPECT_EQ(error_of(MessageType::kTelemetry, j),
            "invalid_argument: fsm_state: byte 6 is 0x0a, allowed are A-Z a-z 0-9 . _ -");
}

TEST(RuleM09, QueryLongerThanTheLabelLimitIsRefusedWithItsGroupAndLength) {
  TaskMsg t{7, fuzz::sample_goal()};
  ASSERT_GE(t.goal.groups.size(), 1u);
  t.goal.groups.back().query = std::string(kMaxLabelLength, 'q');
  EXPECT_TRUE(check_label_limits(t.goal).ok());
  EXPECT_TRUE(parse_task(encode_task(t)).ok());
  t.goal.groups.back().query = std::string(143, 'q');
  const std::string g = std::to_string(t.goal.groups.size() - 1);
  const Status s = check_label_limits(t.goal);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().code, ErrorCode::kTooLarge);
  EXPECT_EQ(s.error().message, "group " + g + " query: 143 bytes, the wire allows 128");
  auto parsed = parse_task(encode_task(t));
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.error().message.find("group " + g + " query: 143 bytes, the wire allows 128"), std::string::npos)
      << parsed.error().message;
}

}  // namespace
}  // namespace grasp::proto
