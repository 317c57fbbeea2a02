#pragma once
// Logging set-up for both daemons (grasp-fw, grasp-host): where the lines go and at which level.
//
// Under systemd, stderr is a stream into the journal and the service gets JOURNAL_STREAM =
// "<device>:<inode>" of that stream (systemd.exec(5)). Then the logger writes to the journal
// itself (spdlog's systemd sink): each line carries its priority (warn -> 4, error -> 3, ...) and
// no timestamp of its own, since the journal stamps every entry. Anywhere else the lines go to
// stderr with spdlog's usual timestamped pattern.

#include <sys/types.h>
#include <string>
#include <string_view>

namespace grasp::log {

// True when `journal_stream` ("8:1234") names the device and inode of stderr: the check
// systemd.exec(5) asks for, since a child that inherits the variable may have another stderr.
// Malformed text is false.
bool names_stream(std::string_view journal_stream, dev_t device, ino_t inode) noexcept;

// Installs the default logger named `program`: the journal sink when stderr is the journal,
// else stderr. Call once at start, before any thread logs.
void init(const std::string& program);

// Sets the level: `configured` (the config's log_level, or --log-level over it), unless
// SPDLOG_LEVEL is set, which wins (spdlog's own syntax: "debug", or "warn,grasp-fw=debug").
// Returns the level in force, by name, for the start-up line.
std::string apply_level(const std::string& configured);

// Whether init() chose the journal (for the start-up line and the tests).
bool using_journal() noexcept;

}  // namespace grasp::log
