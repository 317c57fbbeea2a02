#!/usr/bin/env python3
"""Turns `grasp-bench sim-config`'s output (a calibrated config: the sim's servo actuators and
shelf homography) into the system test's "real hardware" config: servos on sysfs PWM under a
tmpfs tree the test reads back, both cameras replaying recorded frames, the link to the
container's grasp-host with the installed key.
usage: make_hw_config.py SIM_CONFIG.json PWM_ROOT FRAMES_DIR > firmware-hw.json"""
import json
import sys

cfg = json.load(open(sys.argv[1]))
pwm_root, frames = sys.argv[2], sys.argv[3]
cfg["link"] = {"host": "127.0.0.1", "port": 7700, "robot_name": "systest-pi", "psk_file": "/etc/grasp/psk"}
cfg["run"] = {"backend": "config", "log_level": "info", "telemetry_period_ms": 200, "stats_interval_s": 0}
cfg["servo"] = {"backend": "sysfs_pwm",
                "sysfs_pwm": {"root": pwm_root, "channels": [[0, ch] for ch in range(7)]}}
for name in ("effector", "shelf"):
    cam = cfg["cameras"][name]
    cam.update({"backend": "replay", "replay_dir": f"{frames}/{name}", "fps": 10 if name == "effector" else 1})
json.dump(cfg, sys.stdout, indent=2)
