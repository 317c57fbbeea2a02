#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "grasp/session/handshake.hpp"
#include "grasp/session/watchdog.hpp"

namespace grasp::session {
namespace {

TEST(ConfigRules, AKeyIsRequiredUnlessUnsignedIsAllowedAndMustBeLongEnough) {
  EXPECT_TRUE(validate_psk(std::vector<std::uint8_t>(32, 1), false).ok());
  EXPECT_TRUE(validate_psk({}, true).ok());
  auto missing = validate_psk({}, false);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("link.psk_hex"), std::string::npos);
  auto short_key = validate_psk(std::vector<std::uint8_t>(proto::kMinPskSize - 1, 1), true);
  ASSERT_FALSE(short_key.ok());
  EXPECT_NE(short_key.error().message.find("must be >= "), std::string::npos);
}

TEST(ConfigRules, HeartbeatLimitsNameTheKey) {
  EXPECT_TRUE(validate(HeartbeatConfig{}).ok());
  auto fast = validate(HeartbeatConfig{5, 3});
  ASSERT_FALSE(fast.ok());
  EXPECT_NE(fast.error().message.find("link.heartbeat_period_ms"), std::string::npos);
  auto misses = validate(HeartbeatConfig{200, 0});
  ASSERT_FALSE(misses.ok());
  EXPECT_NE(misses.error().message.find("link.heartbeat_miss_limit"), std::string::npos);
}

}  // namespace
}  // namespace grasp::session
