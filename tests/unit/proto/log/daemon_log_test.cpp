// Where the daemons' log lines go (the journal only when stderr is the journal stream) and which
// level wins (SPDLOG_LEVEL over the configured one).
#include "grasp/log/daemon_log.hpp"

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

namespace grasp::log {
namespace {

TEST(JournalStream, NamesStreamOnlyForTheExactDeviceAndInode) {
  EXPECT_TRUE(names_stream("8:1234", 8, 1234));
  EXPECT_FALSE(names_stream("8:1235", 8, 1234));
  EXPECT_FALSE(names_stream("9:1234", 8, 1234));
}

TEST(JournalStream, MalformedTextIsNotTheJournal) {
  for (const char* bad : {"", ":", "8:", ":1234", "8-1234", "8:12x", "x:1", "8:1234:5", "-1:2"}) {
    EXPECT_FALSE(names_stream(bad, 8, 1234)) << bad;
  }
}

// A JOURNAL_STREAM inherited from a parent whose stderr was the journal, while this stderr is
// something else (a pipe, a terminal): the lines must stay on stderr.
TEST(JournalStream, AnInheritedVariableForAnotherStreamKeepsStderr) {
  struct stat st {};
  ASSERT_EQ(fstat(STDERR_FILENO, &st), 0);
  const std::string other = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino + 1);
  ::setenv("JOURNAL_STREAM", other.c_str(), 1);
  init("grasp-test");
  EXPECT_FALSE(using_journal());
  ::unsetenv("JOURNAL_STREAM");
}

// The service's case: JOURNAL_STREAM names this very stderr, so the journal sink is used (its
// writes go to journald's socket; without one they are dropped, which this test does not read).
TEST(JournalStream, TheVariableNamingThisStderrSelectsTheJournal) {
  struct stat st {};
  ASSERT_EQ(fstat(STDERR_FILENO, &st), 0);
  const std::string self = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  ::setenv("JOURNAL_STREAM", self.c_str(), 1);
  init("grasp-test");
  EXPECT_TRUE(using_journal());
  ::unsetenv("JOURNAL_STREAM");
  init("grasp-test");
  EXPECT_FALSE(using_journal());
}

TEST(LogLevel, TheConfiguredLevelAppliesWithoutSpdlogLevel) {
  ::unsetenv("SPDLOG_LEVEL");
  init("grasp-test");
  EXPECT_EQ(apply_level("warn"), "warning");
  EXPECT_FALSE(spdlog::should_log(spdlog::level::info));
}

TEST(LogLevel, SpdlogLevelWinsOverTheConfiguredLevel) {
  init("grasp-test");
  ::setenv("SPDLOG_LEVEL", "debug", 1);
  EXPECT_EQ(apply_level("warn"), "debug");
  EXPECT_TRUE(spdlog::should_log(spdlog::level::debug));
  ::unsetenv("SPDLOG_LEVEL");
  apply_level("info");
}

}  // namespace
}  // namespace grasp::log
