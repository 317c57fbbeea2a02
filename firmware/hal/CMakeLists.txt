# grasp_hal: narrow hardware interfaces (clock, servo, camera, jpeg) and the backends that need
# no device library. Device-library backends are separate targets so a build without them works.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)

add_library(grasp_hal
  src/clock.cpp
  src/servo.cpp
)
target_include_directories(grasp_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_hal PUBLIC grasp_proto Threads::Threads PRIVATE PkgConfig::TURBOJPEG PkgConfig::PNG)
