# Laptop daemon grasp-host. perception/ and planner/ are pure libraries; render/ draws
# pictures; app/ is the daemon and the CLI verbs.
foreach(dir perception planner render link report record app)
  add_subdirectory(${dir})
endforeach()
