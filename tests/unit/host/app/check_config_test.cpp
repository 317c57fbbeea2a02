// grasp-host check-config: the config as serve reads it, plus the checks serve would only meet
// later (detector files, the task instruction). In-process through run_cli().
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "grasp/testing/temp_dir.hpp"
#include "run_cli.hpp"

namespace grasp::host {
namespace {

using grasp::testing::run_grasp_host;
using grasp::testing::TempDir;
using grasp::testing::touch;

constexpr const char* kHex = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";

class CheckConfig : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const nlohmann::json& j) {
    std::string p = (dir_.path() / name).string();
    touch(p, j.dump());
    return p;
  }
  TempDir dir_;
};

TEST_F(CheckConfig, AValidConfigPrintsTheEffectiveConfigWithoutTheKey) {
  const auto cfg = write("host.json", {{"link", {{"port", 7811}, {"psk_hex", kHex}}}});
  const auto r = run_grasp_host({"check-config", cfg});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["link"]["port"], 7811);
  EXPECT_EQ(j["link"]["psk"], "32 bytes");
  EXPECT_EQ(r.out.find(kHex), std::string::npos) << "the key itself is never printed";
}

// The installed case: the file names a key file the check cannot read, the flag names one it can.
TEST_F(CheckConfig, PskFileFlagOverridesTheConfigsKeyFile) {
  const auto cfg = write("host.json", {{"link", {{"psk_file", "/nonexistent/psk"}}}});
  const std::string key = (dir_.path() / "psk").string();
  touch(key, std::string(kHex) + "\n");
  EXPECT_EQ(run_grasp_host({"check-config", cfg, "--psk-file", key}).exit_code, kExitOk);
  const auto r = run_grasp_host({"check-config", cfg});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("grasp-host check-config: link.psk_file: cannot read \"/nonexistent/psk\""), std::string::npos)
      << r.err;
}

TEST_F(CheckConfig, ABadKeyIsNamedWithTheFile) {
  const auto cfg = write("host.json", {{"link", {{"psk_hex", kHex}, {"max_sessions", 0}}}});
  const auto r = run_grasp_host({"check-config", cfg});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find(cfg + ": link.max_sessions: must be in [1, 1024], got 0"), std::string::npos) << r.err;
}

TEST_F(CheckConfig, TheKserveSectionIsValidatedWithItsFiles) {
  const auto cfg = write("host.json", {{"link", {{"psk_hex", kHex}}},
                                       {"detector", "kserve"},
                                       {"kserve",
                                        {{"url", "http://127.0.0.1:8000"},
                                         {"model", "groundingdino"},
                                         {"vocab", "/nonexistent/vocab.txt"},
                                         {"token_file", "/nonexistent/token"}}}});
  auto r = run_grasp_host({"check-config", cfg});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("kserve.vocab: cannot read \"/nonexistent/vocab.txt\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("kserve.token_file: cannot read \"/nonexistent/token\""), std::string::npos) << r.err;
  const std::string vocab = (dir_.path() / "vocab.txt").string();
  touch(vocab, "[PAD]\n");
  const auto ok = write("ok.json", {{"link", {{"psk_hex", kHex}}},
                                    {"detector", "kserve"},
                                    {"kserve", {{"url", "http://127.0.0.1:8000"}, {"vocab", vocab}, {"token", "t"}}}});
  r = run_grasp_host({"check-config", ok});
  ASSERT_EQ(r.exit_code, kExitOk) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["kserve"]["token"], "(set)");  // never printed
}

TEST_F(CheckConfig, AKserveTokenInClearTextToARemoteHostIsRefused) {
  const auto cfg = write("host.json", {{"link", {{"psk_hex", kHex}}},
                                       {"detector", "kserve"},
                                       {"kserve", {{"url", "http://gpu.lab:8000"}, {"vocab", "/v"}, {"token", "t"}}}});
  const auto r = run_grasp_host({"check-config", cfg});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("kserve.token: refusing to send the bearer token in clear text to gpu.lab"), std::string::npos)
      << r.err;
}

TEST_F(CheckConfig, MissingDetectorFilesAreNamed) {
  const auto cfg =
      write("host.json", {{"link", {{"psk_hex", kHex}}},
                          {"detector", "gdino"},
                          {"gdino", {{"model", "/nonexistent/model.pt"}, {"vocab", "/nonexistent/vocab.txt"}}}});
  const auto r = run_grasp_host({"check-config", cfg});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("gdino.model: cannot read \"/nonexistent/model.pt\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gdino.vocab: cannot read \"/nonexistent/vocab.txt\""), std::string::npos) << r.err;
  // Where the gdino plugin is not built (the cross build has no libtorch) its absence is a third
  // error, named with the package to install.
  const bool no_plugin = r.err.find("apt install grasp-host-gdino") != std::string::npos;
  EXPECT_NE(r.err.find(no_plugin ? "3 error(s)" : "2 error(s)"), std::string::npos) << r.err;
}

TEST_F(CheckConfig, ATaskInstructionThatDoesNotPlanIsAnError) {
  const auto ok = write(
      "ok.json", {{"link", {{"psk_hex", kHex}}}, {"task", {{"instruction", "put the blue objects on the top shelf"}}}});
  EXPECT_EQ(run_grasp_host({"check-config", ok}).exit_code, kExitOk);
  const auto bad = write("bad.json", {{"link", {{"psk_hex", kHex}}}, {"task", {{"instruction", "hello"}}}});
  const auto r = run_grasp_host({"check-config", bad});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("task.instruction: "), std::string::npos) << r.err;
}

TEST_F(CheckConfig, AnUnreadableConfigIsAUsageError) {
  const auto r = run_grasp_host({"check-config", "/nonexistent/host.json"});
  EXPECT_EQ(r.exit_code, kExitUsage);
  EXPECT_NE(r.err.find("cannot read \"/nonexistent/host.json\""), std::string::npos) << r.err;
}

}  // namespace
}  // namespace grasp::host
