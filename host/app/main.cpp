// grasp-host: the laptop daemon and its CLI verbs (cli.cpp).
#include "cli.hpp"
#include "grasp/log/daemon_log.hpp"

int main(int argc, char** argv) {
  // Under systemd the lines go to the journal with their priorities (grasp/log/daemon_log.hpp).
  grasp::log::init("grasp-host");
  return grasp::host::run_cli(argc, argv);
}
