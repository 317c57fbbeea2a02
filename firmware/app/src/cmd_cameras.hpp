#pragma once
// grasp-fw's camera verbs (private to the executable; main.cpp registers them).

#include <string>

#include "grasp/app/daemon.hpp"

namespace grasp::app {

// `grasp-fw list-cameras`: every camera libcamera sees (camera_report.hpp's format). Exits 0, with
// no camera too; 1 when libcamera cannot start or this grasp-fw was built without it.
int run_list_cameras();

// `grasp-fw probe FILE [--snapshot DIR]`: loads FILE as `run` does, opens the servo and then every
// configured camera at once (open_hardware_cameras, the daemon's own factory), configures them as
// `run` does and reports one line each. With a snapshot folder, starts all the cameras together
// and writes one JPEG per camera (DIR/effector.jpg, DIR/shelf.jpg). Exits 0 when everything
// opened, 2 on a config error, 3 when a device failed.
int run_probe(const RunOptions& options, const std::string& snapshot_dir);

}  // namespace grasp::app
