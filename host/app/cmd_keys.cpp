// grasp-host keys: make link keys (hex on stdout, one line; redirect it into a file).
//   keys new                                   a random 32-byte key (a master, an operator key, or a
//                                              robot key for link.key_dir)
//   keys derive --master FILE --robot NAME     robot NAME's key derived from the master (HKDF-SHA256)
//   keys operator --master FILE                the operator key derived from the master
// Exit 0 ok, 2 bad flags or an unreadable/short master.
#include <CLI/CLI.hpp>

#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "grasp/session/keys.hpp"

namespace grasp::host {
namespace {

struct KeysArgs {
  std::string master;
  std::string robot;
  CLI::App* new_cmd = nullptr;
  CLI::App* derive_cmd = nullptr;
  CLI::App* operator_cmd = nullptr;
};

int print_or_fail(const Result<session::Psk>& key) {
  if (!key) {
    std::cerr << "grasp-host keys: " << key.error().message << '\n';
    return kExitUsage;
  }
  std::cout << session::key_hex(*key);
  return kExitOk;
}

int run_keys(const KeysArgs& a) {
  if (a.new_cmd->parsed()) return print_or_fail(session::new_key());
  auto master = session::psk_from_file("--master", a.master);
  if (!master) return print_or_fail(master.error());
  if (a.derive_cmd->parsed()) {
    if (!session::is_key_file_name(a.robot)) {
      std::cerr << "grasp-host keys: --robot: must be 1..64 of A-Z a-z 0-9 . _ - (not starting with '.'), got '"
                << a.robot << "'\n";
      return kExitUsage;
    }
    return print_or_fail(session::derive_robot_key(*master, a.robot));
  }
  return print_or_fail(session::derive_operator_key(*master));
}

}  // namespace

CommandRunner add_keys_command(CLI::App& app) {
  auto args = std::make_shared<KeysArgs>();
  CLI::App* sub = app.add_subcommand("keys", "Make link keys: a new random key, or keys derived from a master key");
  sub->require_subcommand(1);
  args->new_cmd = sub->add_subcommand("new", "Print a new random 32-byte key as hex");
  args->derive_cmd = sub->add_subcommand("derive", "Print the key of one robot, derived from the master key");
  args->derive_cmd->add_option("--master", args->master, "file holding the master key as hex")->required();
  args->derive_cmd->add_option("--robot", args->robot, "the robot's name (its link.robot_name)")->required();
  args->operator_cmd = sub->add_subcommand("operator", "Print the operator key, derived from the master key");
  args->operator_cmd->add_option("--master", args->master, "file holding the master key as hex")->required();
  return [args] { return run_keys(*args); };
}

}  // namespace grasp::host
