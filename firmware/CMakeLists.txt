# Pi daemon grasp-fw. control/ is pure logic; hal/ wraps hardware; sim/ is the simulated
# world behind the hal/ interfaces; app/ is the daemon.
foreach(dir control calib hal sim link app)
  add_subdirectory(${dir})
endforeach()
