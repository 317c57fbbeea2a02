#include "grasp/log/daemon_log.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <charconv>
#include <cstdlib>
#include <memory>

#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#if GRASP_HAVE_SYSTEMD
#include <spdlog/sinks/systemd_sink.h>
#endif

namespace grasp::log {
namespace {

std::atomic<bool> g_journal{false};

template <typename T>
bool parse_number(std::string_view text, T& out) {
  if (text.empty()) return false;
  unsigned long long v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size()) return false;
  out = static_cast<T>(v);
  return static_cast<unsigned long long>(out) == v;
}

bool stderr_is_journal() noexcept {
  const char* js = std::getenv("JOURNAL_STREAM");
  if (js == nullptr) return false;
  struct stat st {};
  if (fstat(STDERR_FILENO, &st) != 0) return false;
  return names_stream(js, st.st_dev, st.st_ino);
}

}  // namespace

bool names_stream(std::string_view journal_stream, dev_t device, ino_t inode) noexcept {
  const auto colon = journal_stream.find(':');
  if (colon == std::string_view::npos) return false;
  dev_t d = 0;
  ino_t i = 0;
  if (!parse_number(journal_stream.substr(0, colon), d) || !parse_number(journal_stream.substr(colon + 1), i)) {
    return false;
  }
  return d == device && i == inode;
}

void init(const std::string& program) {
  std::shared_ptr<spdlog::logger> logger;
#if GRASP_HAVE_SYSTEMD
  if (stderr_is_journal()) {
    // The identifier is the program, so `journalctl -t grasp-fw` finds its lines.
    logger = std::make_shared<spdlog::logger>(program, std::make_shared<spdlog::sinks::systemd_sink_mt>(program));
    g_journal = true;
  }
#endif
  if (!logger) {
    // Not through spdlog's registry factory: a second init() (tests) must not throw on the name.
    logger = std::make_shared<spdlog::logger>(program, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    g_journal = false;
  }
  spdlog::set_default_logger(logger);
}

std::string apply_level(const std::string& configured) {
  spdlog::set_level(spdlog::level::from_str(configured));
  const char* env = std::getenv("SPDLOG_LEVEL");
  if (env != nullptr && *env != '\0') spdlog::cfg::load_env_levels();
  const auto name = spdlog::level::to_string_view(spdlog::default_logger()->level());
  return std::string(name.data(), name.size());
}

bool using_journal() noexcept { return g_journal; }

}  // namespace grasp::log
