# Laptop daemon grasp-host. perception/ and planner/ are pure libraries; render/ draws
# pictures; app/ is the daemon and the CLI verbs.
include(GraspOpenCV)  # target grasp::opencv
foreach(dir perception planner render link report app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
