#include "serve_args.hpp"

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "grasp/log/daemon_log.hpp"

namespace grasp::host {

namespace hl = grasp::host_link;

std::string effective_config_path(const std::string& given) {
  std::error_code ec;
  if (given.empty() && std::filesystem::exists(kDefaultHostConfig, ec)) return kDefaultHostConfig;
  return given;
}

std::optional<int> load_effective_config(const ServeArgs& a, const std::string& verb, hl::ServeConfig& cfg) {
  const std::string who = "grasp-host " + verb + ": ";
  const std::string path = effective_config_path(a.config_path);
  if (!path.empty()) {
    auto c = hl::load_serve_config(path);
    if (!c) {
      std::cerr << who << c.error().message << '\n';
      return kExitUsage;
    }
    cfg = std::move(*c);
  }
  cfg.path = path;
  // Flags override the file.
  if (!a.bind.empty()) cfg.server.bind_address = a.bind;
  if (a.port >= 0) cfg.server.port = static_cast<std::uint16_t>(a.port);
  if (a.allow_unsigned) cfg.server.allow_unsigned = true;
  // The keys are read last, after every flag: the unit passes its credential with a key flag,
  // and the files the config names may be ones only root can read.
  auto keys = hl::resolve_link_keys({a.psk_file, a.key_dir, a.master_key_file, a.operator_key_file},
                                    std::getenv("GRASP_LINK_PSK"), cfg.psk_source);
  if (!keys) {
    std::cerr << who << keys.error().message << '\n';
    return kExitUsage;
  }
  cfg.server.keys = std::move(keys->ring);
  cfg.server.psk = std::move(keys->psk);
  if (!a.detector.empty()) cfg.detector = a.detector;
  if (!a.model.empty() && a.detector.empty()) cfg.detector = "gdino";
  if (!a.task.empty()) cfg.task_instruction = a.task;
  if (!a.planner.empty()) cfg.task_planner = a.planner;
  if (!a.log_level.empty()) cfg.log_level = a.log_level;
  grasp::log::apply_level(cfg.log_level);

  if (auto s = hl::validate(cfg.server); !s) {
    std::cerr << who << s.error().message
              << (cfg.server.psk.empty() && cfg.server.keys.is_unsigned()
                      ? " (make a master key with: grasp-host keys new > /etc/grasp/master.key)"
                      : "")
              << '\n';
    return kExitUsage;
  }
  return std::nullopt;
}

}  // namespace grasp::host
