# grasp_sim: the simulated world (table, shelf, objects, arm, servo dynamics, cameras,
# grasp model, scenarios, detector error injection, the kinematic and MuJoCo physics engines)
# and its hal/ backends.
# Pure C++ + Eigen: no OpenCV, so it cross-builds for aarch64 with the firmware. Frames are
# grasp::image::RgbImage (proto/image; the renderer uses only the type, not the codecs).

add_library(grasp_sim
  src/servo.cpp
  src/arm.cpp
  src/objects.cpp
  src/grasp_model.cpp
  src/render.cpp
  src/world.cpp
  src/scenario.cpp
  src/detection_noise.cpp
  src/physics.cpp
  src/mjcf.cpp
  src/engine/kinematic_engine.cpp
)
# The MuJoCo engine when MuJoCo was found (cmake/GraspDependencies.cmake); without it,
# Physics::kMujoco is an error naming the package.
if(GRASP_HAVE_MUJOCO)
  target_sources(grasp_sim PRIVATE src/engine/mujoco_engine.cpp)
  target_link_libraries(grasp_sim PRIVATE mujoco::mujoco)
  target_compile_definitions(grasp_sim PUBLIC GRASP_HAVE_MUJOCO)
else()
  target_sources(grasp_sim PRIVATE src/engine/mujoco_unavailable.cpp)
endif()
add_library(grasp::sim ALIAS grasp_sim)
target_include_directories(grasp_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_sim PUBLIC grasp::proto grasp::image Eigen3::Eigen Threads::Threads)
# Same seed, same frames on the laptop and on the Pi: GCC contracts a*b+c into one fused
# multiply-add on aarch64 by default (not on x86-64 without -mfma), which rounds differently, so
# scene layouts drifted by an ulp and rendered frames by a few pixels. Off, x86-64 code is
# unchanged (it had nothing to fuse) and aarch64 rounds like it; the per-pixel loop has few
# multiply-adds to lose (not measured on a Pi). Eigen's NEON products fuse regardless: render.cpp
# writes its float maths out for that reason.
target_compile_options(grasp_sim PRIVATE -ffp-contract=off)

# hal/ backends over the world (SimServoOutput, SimCamera); separate so grasp_sim itself
# needs nothing but Eigen and proto/.
if(TARGET grasp_hal)
  add_library(grasp_sim_hal src/sim_hal.cpp)
  add_library(grasp::sim_hal ALIAS grasp_sim_hal)
  target_link_libraries(grasp_sim_hal PUBLIC grasp::sim grasp::hal)
endif()
