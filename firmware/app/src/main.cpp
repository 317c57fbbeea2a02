// grasp-fw: the Pi daemon's command line. Verbs here: run, bench-loop, check-config; list-cameras and
// probe are in cmd_cameras.cpp, the bring-up verbs jog, calibrate-servos and calibrate-shelf in
// calibration_verbs.hpp.
#include <cstdio>
#include <iostream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "calibration_verbs.hpp"
#include "grasp/app/bench_loop.hpp"
#include "grasp/app/config.hpp"
#include "grasp/app/daemon.hpp"  // run
#include "grasp/log/daemon_log.hpp"

#include "cmd_cameras.hpp"  // list-cameras, probe

#ifndef GRASP_VERSION
#define GRASP_VERSION "0.0.0"
#endif

namespace {

int run_bench_loop_command(grasp::app::BenchLoopOptions& bench, const std::string& png, bool no_cyclic) {
  bench.run_cyclictest = !no_cyclic;
  if (!png.empty()) bench.png = png;
  auto r = grasp::app::run_bench_loop(bench);
  if (!r) {
    spdlog::error("{}", r.error().message);
    return 1;
  }
  std::fputs(r->text(bench).c_str(), stdout);
  if (bench.png) {
    std::printf("  chart: %s (blue grasp-fw, orange cyclictest; log count; x ticks every 10 bars)\n", png.c_str());
  }
  return 0;
}

int run_check_config(const grasp::app::RunOptions& check_opts) {
  const auto loaded = grasp::app::load_daemon_config(check_opts);
  if (!loaded.config) {
    for (const auto& e : loaded.errors) fmt::print(stderr, "{}: {}\n", check_opts.config_path, e);
    fmt::print(stderr, "{}: {} error(s)\n", check_opts.config_path, loaded.errors.size());
    return grasp::app::kExitConfig;
  }
  std::cout << grasp::app::to_json(*loaded.config).dump(2) << "\n";
  return grasp::app::kExitOk;
}

}  // namespace

// CLI11 throws outside app.parse() only for a mistake in the option set-up (a duplicate name),
// where terminating with its message is the right outcome; parse errors are caught below.
// NOLINTNEXTLINE(bugprone-exception-escape)
int main(int argc, char** argv) {
  // Under systemd the lines go to the journal with their priorities (grasp/log/daemon_log.hpp).
  grasp::log::init("grasp-fw");
  CLI::App app{"grasp-fw: GRASP Raspberry Pi firmware daemon"};
  app.set_version_flag("--version", std::string("grasp-fw ") + GRASP_VERSION);
  app.require_subcommand(1);

  grasp::app::BenchLoopOptions bench;
  std::string png;
  auto* bl = app.add_subcommand("bench-loop", "measure the RT loop's wake-up latency against cyclictest");
  bl->add_option("--rate", bench.rate_hz, "loop rate in Hz")->check(CLI::Range(1.0, 1000.0));
  bl->add_option("--seconds", bench.seconds, "duration in seconds")->check(CLI::Range(1.0, 3600.0));
  bl->add_option("--priority", bench.priority, "SCHED_FIFO priority for both")->check(CLI::Range(1, 99));
  bl->add_flag("--load", bench.load, "run CPU + memory load threads meanwhile");
  bl->add_option("--png", png, "write the histogram chart to this PNG");
  bl->add_option("--cyclictest", bench.cyclictest, "path to cyclictest");
  bl->add_flag("--sequential", bench.sequential, "run cyclictest after the loop instead of concurrently");
  bool no_cyclic = false;
  bl->add_flag("--no-cyclictest", no_cyclic, "do not run cyclictest");
  bl->add_option("--histogram-max-us", bench.histogram_max_us, "histogram range (1 us buckets)")
      ->check(CLI::Range(100, 100000));

  // check-config and probe read the file exactly as `run` does (grasp::app::load_daemon_config),
  // with the same overrides, so checking /etc/grasp/firmware.json checks what the service loads.
  auto add_overrides = [](CLI::App* sub, grasp::app::RunOptions& o) {
    sub->add_option("--backend", o.backend, "config (default), sim, replay or hardware")
        ->check(CLI::IsMember({"config", "sim", "replay", "hardware"}));
    sub->add_option("--host", o.host, "grasp-host address (overrides link.host)");
    sub->add_option("--port", o.port, "grasp-host port (overrides link.port)")->check(CLI::Range(1, 65535));
    sub->add_option("--robot-name", o.robot_name, "this robot's name (overrides link.robot_name)");
    sub->add_option("--psk-file", o.psk_file, "file holding the pre-shared key as hex (or env GRASP_LINK_PSK)");
  };
  grasp::app::RunOptions check_opts;
  auto* cc = app.add_subcommand(
      "check-config", "validate a whole grasp-fw run config file (every section) and print the effective config");
  cc->add_option("file", check_opts.config_path, "JSON config (e.g. /etc/grasp/firmware.json)")->required();
  add_overrides(cc, check_opts);

  grasp::app::RunOptions probe_opts;
  std::string snapshot_dir;
  auto* pr = app.add_subcommand("probe", "open the servo and all the cameras a config names at once, as run does");
  pr->add_option("file", probe_opts.config_path, "JSON config")->required();
  add_overrides(pr, probe_opts);
  pr->add_option("--snapshot", snapshot_dir, "write one JPEG per camera into this folder (effector.jpg, shelf.jpg)");
  auto* lc = app.add_subcommand("list-cameras", "list the cameras libcamera sees: id, model, location, formats");

  // run: the daemon (firmware/link/daemon.hpp; exit codes 0 ok, 1 runtime, 2 config).
  grasp::app::RunOptions run_opts;
  auto* rn = app.add_subcommand("run", "run the daemon: cameras -> host link -> RT control loop -> servos");
  run_opts.config_path = "/etc/grasp/firmware.json";  // what the package installs and the unit runs
  rn->add_option("--config", run_opts.config_path, "JSON config (default: /etc/grasp/firmware.json)");
  add_overrides(rn, run_opts);
  rn->add_option("--log-level", run_opts.log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  rn->add_option("--duration", run_opts.duration_s, "shut down (safe pose first) after this many seconds")
      ->check(CLI::Range(0.0, 1e9));
  rn->add_flag("--realtime", run_opts.realtime, "sim backend: pace the world in real time (default: lockstep, faster)");
  rn->add_flag("--exit-when-done", run_opts.exit_when_done, "shut down (safe pose first) when the task ends DONE");
  rn->add_option("--task-time-limit", run_opts.task_time_limit_s,
                 "shut down (safe pose first) if the task is not DONE after this many seconds of loop time")
      ->check(CLI::Range(0.0, 1e9));
  rn->add_option("--sim-result", run_opts.sim_result,
                 "sim backend: write the world's ground truth (JSON) here at exit");

  grasp::app::verbs::CalibrationVerbs calibration_verbs;
  grasp::app::verbs::add_calibration_verbs(app, calibration_verbs);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11's own codes (106 for a missing argument, ...) would break the documented contract:
    // every usage error is exit 2, like a config error (--help and --version stay 0).
    const int rc = app.exit(e);
    return rc == 0 ? grasp::app::kExitOk : grasp::app::kExitConfig;
  }

  if (*rn) return grasp::app::run_daemon(run_opts);

  if (*bl) return run_bench_loop_command(bench, png, no_cyclic);
  if (*cc) return run_check_config(check_opts);
  if (*pr) return grasp::app::run_probe(probe_opts, snapshot_dir);
  if (*lc) return grasp::app::run_list_cameras();
  if (const int rc = grasp::app::verbs::run_calibration_verb(calibration_verbs); rc >= 0) return rc;
  return 0;
}
