#pragma once
// grasp-host's command line in-process: run_cli() with std::cout and std::cerr captured.
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"

namespace grasp::testing {

struct CliRun {
  int exit_code = -1;
  std::string out;  // what went to std::cout
  std::string err;  // what went to std::cerr
};

// args without the program name: run_grasp_host({"plan", "--json", "..."}).
inline CliRun run_grasp_host(const std::vector<std::string>& args) {
  struct Capture {
    std::ostream& stream;
    std::streambuf* old;
    Capture(std::ostream& s, std::ostringstream& into) : stream(s), old(s.rdbuf(into.rdbuf())) {}
    ~Capture() { stream.rdbuf(old); }
  };
  std::vector<const char*> argv{"grasp-host"};
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  CliRun r;
  {
    Capture co(std::cout, out), ce(std::cerr, err);
    r.exit_code = host::run_cli(static_cast<int>(argv.size()), argv.data());
  }
  r.out = out.str();
  r.err = err.str();
  return r;
}

}  // namespace grasp::testing
