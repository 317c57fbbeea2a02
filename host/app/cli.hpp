#pragma once
// The grasp-host command line as a function: main() is `return run_cli(argc, argv)`, and the
// host/app tests call it in-process. Usage and verb output go to std::cout / std::cerr (CLI11's
// help and errors included); the return value is the process exit code (commands.hpp).
namespace grasp::host {

int run_cli(int argc, const char* const* argv);

}  // namespace grasp::host
