// grasp-host serve [--config FILE] [--task "<instruction>"] ...: the robot link server.
// --record DIR writes every robot session to an MCAP file (host/record). Runs until SIGINT/SIGTERM
// (exit 0), or with --exit-after-task until the robot reports DONE. Exit 2: bad config/flags; exit 1:
// cannot start (port in use, detector cannot load, the --task instruction does not plan).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>
#include <boost/asio.hpp>

#include "commands.hpp"
#include "detector_setup.hpp"
#include "grasp/host_link/observer_fanout.hpp"
#include "grasp/host_link/serve_config.hpp"
#include "grasp/host_link/server.hpp"
#include "grasp/host_record/session_recorder.hpp"
#include "grasp/host_report/task_recorder.hpp"
#include "grasp/planner/planner.hpp"
#include "grasp/session/psk.hpp"
#include "serve_args.hpp"

namespace grasp::host {
namespace {

namespace hl = grasp::host_link;

// The "planner" section comes from the serve config already read (wrapped, so its errors are
// named "planner.<key>"); a config without one plans on the default workspace.
Result<proto::TaskMsg> plan_task(const std::string& instruction, const std::string& planner_kind, bool fallback,
                                 const nlohmann::json& planner_section, std::uint32_t task_id) {
  planner::PlannerConfig pc;
  if (!planner_section.is_null()) {
    auto c = planner::planner_config_from_json({{"planner", planner_section}});
    if (!c) return c.error();
    pc = std::move(*c);
  }
  planner::apply_env(pc.llm, [](const char* name) { return std::getenv(name); });
  std::unique_ptr<planner::LlmPlanner> llm;
  const bool use_llm = planner_kind == "llm";
  if (use_llm) llm = std::make_unique<planner::LlmPlanner>(pc.llm, pc.workspace, planner::make_curl_client());
  auto outcome = planner::plan(instruction, pc, use_llm ? planner::PlannerKind::kLlm : planner::PlannerKind::kRules,
                               fallback, llm.get());
  if (!outcome) return outcome.error();
  if (outcome->llm_error) spdlog::warn("planner: LLM failed ({}); used the rule compiler", outcome->llm_error->message);
  proto::TaskMsg t;
  t.task_id = task_id;
  t.goal = std::move(outcome->goal);
  return t;
}

// Logs the server's counters every interval_s seconds (never when interval_s <= 0).
void schedule_stats(boost::asio::steady_timer& timer, std::int64_t interval_s, hl::Server& server) {
  if (interval_s <= 0) return;
  timer.expires_after(std::chrono::seconds(interval_s));
  timer.async_wait([&timer, interval_s, &server](const boost::system::error_code& ec) {
    if (ec) return;
    const auto s = server.stats();
    spdlog::info(
        "stats: {} connections, {} frames in, {} processed, {} dropped, {} detections out, {} errors "
        "({} jpeg), timeouts: {} handshake / {} slow / {} heartbeat",
        s.active_connections, s.frames_received, s.frames_processed, s.frames_dropped, s.detections_sent,
        s.protocol_errors, s.jpeg_errors, s.handshake_timeouts, s.slow_peer_timeouts, s.heartbeat_timeouts);
    schedule_stats(timer, interval_s, server);
  });
}

// Task progress and its end: polled, because the recorder is fed from the server's threads.
struct TaskWatch {
  boost::asio::io_context& io;
  boost::asio::steady_timer timer;
  const ServeArgs& a;
  std::shared_ptr<host_report::TaskRecorder> recorder;
  const proto::TaskMsg* task;
  int& signal_number;
  bool report_written = false;
  std::int64_t last_progress_ms = 0;
  std::int64_t elapsed_ms = 0;

  void write_report() {
    if (a.report_dir.empty() || report_written) return;
    report_written = true;
    if (auto s = recorder->write(a.report_dir); !s) {
      spdlog::error("report: {}", s.error().describe());
    } else {
      spdlog::info("report written to {}", a.report_dir);
    }
  }

  void arm() {
    if (!recorder) return;
    timer.expires_after(std::chrono::milliseconds(50));
    timer.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      elapsed_ms += 50;
      if (a.progress_period_s > 0 &&
          elapsed_ms - last_progress_ms >= static_cast<std::int64_t>(a.progress_period_s * 1000)) {
        last_progress_ms = elapsed_ms;
        spdlog::info("progress: {}", recorder->progress());
      }
      if (recorder->done()) {
        spdlog::info("task {} done: {}", task->task_id, recorder->progress());
        write_report();
        if (a.exit_after_task) {
          signal_number = 0;
          io.stop();
          return;
        }
      }
      arm();
    });
  }
};

int run_serve(const ServeArgs& a) {
  hl::ServeConfig cfg;
  if (auto rc = load_effective_config(a, "serve", cfg)) return *rc;
  auto spec = detector_spec_from_config(cfg, a.model);
  if (!spec) {
    std::cerr << "grasp-host serve: " << cfg.detector << ": " << spec.error().message << '\n';
    return kExitUsage;
  }
  auto factory = detector_factory(std::move(*spec));
  // Load one detector now so a broken model is a start-up error, not a per-robot surprise.
  if (auto probe = factory(); !probe) {
    std::cerr << "grasp-host serve: detector: " << probe.error().message << '\n';
    return kExitError;
  }
  std::optional<proto::TaskMsg> task;
  if (!cfg.task_instruction.empty()) {
    auto t = plan_task(cfg.task_instruction, cfg.task_planner, cfg.task_fallback_rules, cfg.planner, 1);
    if (!t) {
      std::cerr << "grasp-host serve: --task: " << t.error().message << '\n';
      return kExitError;
    }
    task = std::move(*t);
    spdlog::info("task 1 planned: \"{}\"", task->goal.instruction);
    for (const auto& g : task->goal.groups) spdlog::info("  query \"{}\" -> {}", g.query, g.region.name);
  }

  if ((!a.report_dir.empty() || a.exit_after_task || a.progress_period_s > 0) && !task) {
    std::cerr << "grasp-host serve: --report, --exit-after-task and --progress need --task\n";
    return kExitUsage;
  }
  auto server = hl::Server::create(cfg.server, factory);
  if (!server) {
    std::cerr << "grasp-host serve: " << server.error().message << '\n';
    return kExitUsage;
  }
  std::shared_ptr<host_report::TaskRecorder> recorder;
  if (task) {
    recorder = std::make_shared<host_report::TaskRecorder>(
        task->task_id, task->goal,
        [] {
          return static_cast<std::int64_t>(
              std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
                  .count());
        },
        cfg.server.similarity);
  }
  std::shared_ptr<host_record::SessionRecorder> sessions_recorder;
  if (!a.record_dir.empty()) {
    auto r = host_record::SessionRecorder::create({a.record_dir});
    if (!r) {
      std::cerr << "grasp-host serve: --record: " << r.error().message << '\n';
      return kExitError;
    }
    sessions_recorder = std::move(*r);
    spdlog::info("record: every robot session to {}/<robot>-<UTC time>.mcap", a.record_dir);
  }
  auto observers = std::make_shared<hl::ObserverFanout>();
  observers->add(recorder);
  observers->add(sessions_recorder);
  if (!observers->empty()) (*server)->set_observer(observers);
  if (task) (*server)->set_default_task(*task);
  if (auto s = (*server)->start(); !s) {
    std::cerr << "grasp-host serve: " << s.error().message << '\n';
    return kExitError;
  }
  if (!a.port_file.empty()) {
    std::ofstream(a.port_file) << (*server)->port() << '\n';
  }

  boost::asio::io_context io;
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  int signal_number = 0;
  signals.async_wait([&](const boost::system::error_code& ec, int sig) {
    if (!ec) signal_number = sig;
    io.stop();
  });
  boost::asio::steady_timer stats_timer(io);
  schedule_stats(stats_timer, cfg.stats_interval_s, **server);
  TaskWatch watch{io, boost::asio::steady_timer(io), a, recorder, task ? &*task : nullptr, signal_number};
  watch.arm();
  io.run();
  if (signal_number != 0)
    spdlog::info("signal {}: shutting down", signal_number);
  else
    spdlog::info("task finished: shutting down (--exit-after-task)");
  (*server)->stop();
  const auto st = (*server)->stats();
  spdlog::info(
      "link: {} frames received, {} processed ({} after their session closed), {} dropped, {} telemetry, "
      "{} tasks sent",
      st.frames_received, st.frames_processed, st.frames_late, st.frames_dropped, st.telemetry_received, st.tasks_sent);
  if (sessions_recorder) {
    sessions_recorder->stop();  // finalises the files of the sessions stop() just closed
    const auto r = sessions_recorder->stats();
    spdlog::info(
        "record: {} files ({} finalised), {} frames, {} telemetry, {} tasks, {} dropped, {} lost, {} write errors",
        r.files_opened, r.files_closed, r.frames, r.telemetry, r.tasks, r.dropped, r.lost, r.write_errors);
  }
  if (recorder) watch.write_report();
  return kExitOk;
}

}  // namespace

CommandRunner add_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* sub = app.add_subcommand("serve", "Serve robots: frames in, detections + similarity out; send tasks");
  sub->add_option("--config", args->config_path, "host JSON config (default: /etc/grasp/host.json when it exists)");
  sub->add_option("--bind", args->bind, "listen address (default 0.0.0.0)");
  sub->add_option("--port", args->port, "listen port (default 7700; 0 picks a free one)")->check(CLI::Range(0, 65535));
  sub->add_option("--psk-file", args->psk_file,
                  "one key shared by every robot (compatibility mode; or env GRASP_LINK_PSK)");
  sub->add_option("--master-key-file", args->master_key_file,
                  "per-robot keys: the master key they are derived from (grasp-host keys new)");
  sub->add_option("--key-dir", args->key_dir, "per-robot keys: a directory of <robot>.key files");
  sub->add_option("--operator-key-file", args->operator_key_file,
                  "the operator key (with --key-dir; overrides the one derived from the master)");
  sub->add_flag("--allow-unsigned", args->allow_unsigned, "run without a key (development only)");
  sub->add_option("--task", args->task, "plan this instruction and send it to every robot that connects");
  sub->add_option("--planner", args->planner, "rules (default) or llm, for --task")
      ->check(CLI::IsMember({"rules", "llm"}));
  sub->add_option("--detector", args->detector, "embedded (default), gdino or kserve (its settings: the config)")
      ->check(CLI::IsMember({"embedded", "gdino", "kserve"}));
  sub->add_option("--model", args->model, "GroundingDINO TorchScript file (implies --detector gdino)");
  sub->add_option("--log-level", args->log_level, "trace, debug, info, warn, error, critical, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  sub->add_option("--port-file", args->port_file, "write the bound port to this file once listening");
  sub->add_option(
      "--report", args->report_dir,
      "with --task: write the task report (goal.png, contact_sheet.png, final_shelf.png, metrics.json) here");
  sub->add_option("--record", args->record_dir,
                  "record every robot session to DIR/<robot>-<UTC time>.mcap (frames, detections, telemetry, tasks)");
  sub->add_flag("--exit-after-task", args->exit_after_task, "with --task: exit (0) once the robot reports DONE");
  sub->add_option("--progress", args->progress_period_s, "with --task: log the task's progress every this many seconds")
      ->check(CLI::Range(0.0, 3600.0));
  return [args] { return run_serve(*args); };
}

}  // namespace grasp::host
