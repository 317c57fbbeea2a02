// grasp-host: the laptop daemon and its CLI verbs (cli.cpp).
#include "cli.hpp"

int main(int argc, char** argv) { return grasp::host::run_cli(argc, argv); }
