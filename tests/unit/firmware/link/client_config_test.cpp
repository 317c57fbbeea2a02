#include "grasp/link/client_config.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

namespace grasp::link {
namespace {

const std::string kHex = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

std::string error_of(const nlohmann::json& j) {
  auto r = parse_client_config(j);
  return r.ok() ? std::string() : r.error().message;
}

TEST(LinkClientConfig, DefaultsWithAKeyAndEveryKeyRead) {
  auto r = parse_client_config({{"psk_hex", kHex}});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->port, 7700);
  EXPECT_EQ(r->heartbeat.period_ms, 200);
  EXPECT_EQ(r->psk.size(), 32u);
  r = parse_client_config({{"psk_hex", kHex},
                           {"host", "10.0.0.2"},
                           {"port", 9000},
                           {"robot_name", "arm-2"},
                           {"heartbeat_period_ms", 100},
                           {"heartbeat_miss_limit", 5},
                           {"backoff", {{"initial_ms", 50}, {"max_ms", 800}, {"multiplier", 1.5}, {"jitter", 0.2}}}});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->host, "10.0.0.2");
  EXPECT_EQ(r->port, 9000);
  EXPECT_EQ(r->robot_name, "arm-2");
  EXPECT_EQ(r->heartbeat.miss_limit, 5);
  EXPECT_EQ(r->backoff.max_ms, 800);
  EXPECT_DOUBLE_EQ(r->backoff.jitter, 0.2);
}

TEST(LinkClientConfig, ErrorsNameTheKeyAndRange) {
  EXPECT_NE(error_of({{"psk_hex", kHex}, {"prot", 1}}).find("link.prot: unknown key"), std::string::npos);
  EXPECT_NE(error_of({{"psk_hex", kHex}, {"port", 70000}}).find("link.port: must be in [1, 65535], got 70000"),
            std::string::npos);
  EXPECT_NE(error_of({{"psk_hex", kHex}, {"backoff", {{"jitter", 2.0}}}}).find("link.backoff.jitter"),
            std::string::npos);
  EXPECT_NE(error_of({{"psk_hex", "zz"}}).find("link.psk_hex"), std::string::npos);
  EXPECT_NE(error_of(nlohmann::json::object()).find("link.psk_hex: a pre-shared key is required"), std::string::npos);
  EXPECT_NE(error_of({{"psk_hex", kHex}, {"psk_file", "/x"}}).find("not both"), std::string::npos);
  EXPECT_TRUE(parse_client_config({{"allow_unsigned", true}}).ok());
}

TEST(LinkClientConfig, KeyFromAFileIgnoresWhitespace) {
  const std::string path = ::testing::TempDir() + "grasp_psk_test.hex";
  {
    std::ofstream out(path);
    out << "  " << kHex.substr(0, 32) << "\n" << kHex.substr(32) << "\n";
  }
  auto r = parse_client_config({{"psk_file", path}});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->psk.size(), 32u);
  EXPECT_EQ(r->psk[1], 0x11);
  std::remove(path.c_str());
  EXPECT_NE(error_of({{"psk_file", path}}).find("link.psk_file: cannot read"), std::string::npos);
}

}  // namespace
}  // namespace grasp::link
