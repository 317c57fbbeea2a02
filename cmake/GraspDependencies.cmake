# Every third-party dependency, found once for the whole tree. Component CMakeLists link the
# imported targets below and never call find_package themselves, so a version floor or a
# cross-compiling quirk is written in exactly one place.
#
#   always:         Threads, PkgConfig, nlohmann_json, OpenSSL::Crypto, Eigen3::Eigen, spdlog, fmt,
#                   Boost::headers (Asio), grasp::turbojpeg, grasp::png, ZLIB (optional: CRC-32),
#                   grasp::systemd (libsystemd: the journal sink of both daemons, grasp-fw's sd_notify)
#   firmware:       mujoco::mujoco (optional: the simulator's MuJoCo physics, GRASP_HAVE_MUJOCO), grasp::gpiod, grasp::libcamera (optional: their backends are built when found),
#                   grasp::opencv_calib (optional: OpenCV calib3d + aruco for the shelf calibration)
#   host:           CURL::libcurl, CLI11::CLI11, grasp::opencv (cmake/GraspOpenCV.cmake), Torch (per
#                   GRASP_WITH_TORCH)
#   tests:          GTest, benchmark (optional)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(ZLIB QUIET)
find_package(CLI11 QUIET CONFIG)

# pkg-config modules, wrapped in stable grasp:: names (IMPORTED_TARGET names are directory-scoped
# unless GLOBAL).
pkg_check_modules(GRASP_TURBOJPEG REQUIRED IMPORTED_TARGET GLOBAL libturbojpeg)
pkg_check_modules(GRASP_PNG REQUIRED IMPORTED_TARGET GLOBAL libpng)
add_library(grasp::turbojpeg ALIAS PkgConfig::GRASP_TURBOJPEG)
add_library(grasp::png ALIAS PkgConfig::GRASP_PNG)
# Required: grasp-fw runs under Type=notify, and a daemon that never says READY=1 is killed at start.
pkg_check_modules(GRASP_SYSTEMD REQUIRED IMPORTED_TARGET GLOBAL libsystemd)
add_library(grasp::systemd ALIAS PkgConfig::GRASP_SYSTEMD)

if(GRASP_BUILD_FIRMWARE)
  pkg_check_modules(GRASP_GPIOD IMPORTED_TARGET GLOBAL libgpiod)
  if(GRASP_GPIOD_FOUND)
    add_library(grasp::gpiod ALIAS PkgConfig::GRASP_GPIOD)
  else()
    message(STATUS "libgpiod not found: no gpiod soft-PWM servo backend")
  endif()
  # MuJoCo 2.2.2 (Debian 12: libmujoco-dev, amd64 and arm64, co-installable): the simulator's
  # contact physics. Optional so a tree without it still builds the kinematic simulator.
  # Its config calls find_dependency(OpenGL) for MuJoCo's renderer, which we never use and libmujoco
  # does not link; without OpenGL (the arm64 cross build) a stand-in answers that one lookup.
  find_package(OpenGL QUIET)
  set(_grasp_module_path "${CMAKE_MODULE_PATH}")
  if(NOT OpenGL_FOUND)
    list(PREPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_LIST_DIR}/mujoco_shim")
  endif()
  find_package(mujoco QUIET)
  set(CMAKE_MODULE_PATH "${_grasp_module_path}")
  if(TARGET mujoco::mujoco)
    set(GRASP_HAVE_MUJOCO ON)
    # Debian's mujoco config lists /usr/include/libqhull_r/, which only libqhull-dev installs and
    # MuJoCo's public headers never include: keep the include directories that exist.
    get_target_property(_grasp_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
    set(_grasp_mj_keep "")
    foreach(_d IN LISTS _grasp_mj_inc)
      if(EXISTS "${_d}")
        list(APPEND _grasp_mj_keep "${_d}")
      endif()
    endforeach()
    set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_grasp_mj_keep}")
  else()
    set(GRASP_HAVE_MUJOCO OFF)
    message(STATUS "MuJoCo not found: the simulator has the kinematic engine only, no --physics mujoco "
                   "(libmujoco-dev)")
  endif()
  pkg_check_modules(GRASP_LIBCAMERA IMPORTED_TARGET GLOBAL libcamera)
  if(GRASP_LIBCAMERA_FOUND)
    add_library(grasp::libcamera ALIAS PkgConfig::GRASP_LIBCAMERA)
  else()
    message(STATUS "libcamera not found: no libcamera camera backend")
  endif()
  # grasp::opencv_calib: OpenCV's calib3d (cv::findHomography with RANSAC) and contrib's aruco
  # (marker boards), for the shelf calibration (firmware/calib/cv). Optional: their arm64 -dev
  # packages cannot be co-installed with the amd64 ones here, so the aarch64 cross build has
  # neither (a native build on the Pi has both: libopencv-calib3d-dev libopencv-contrib-dev).
  find_path(GRASP_OPENCV_CALIB_INCLUDE opencv2/aruco.hpp PATH_SUFFIXES opencv4)
  foreach(m core imgproc calib3d aruco)
    find_library(GRASP_OPENCV_CALIB_${m} opencv_${m})
  endforeach()
  if(GRASP_OPENCV_CALIB_INCLUDE AND GRASP_OPENCV_CALIB_core AND GRASP_OPENCV_CALIB_imgproc AND
     GRASP_OPENCV_CALIB_calib3d AND GRASP_OPENCV_CALIB_aruco)
    add_library(grasp::opencv_calib INTERFACE IMPORTED GLOBAL)
    target_include_directories(grasp::opencv_calib INTERFACE ${GRASP_OPENCV_CALIB_INCLUDE})
    target_link_libraries(grasp::opencv_calib INTERFACE ${GRASP_OPENCV_CALIB_aruco} ${GRASP_OPENCV_CALIB_calib3d}
                          ${GRASP_OPENCV_CALIB_imgproc} ${GRASP_OPENCV_CALIB_core})
  else()
    message(STATUS "OpenCV calib3d/aruco not found: shelf calibration without RANSAC or marker boards "
                   "(libopencv-calib3d-dev libopencv-contrib-dev)")
  endif()
endif()

if(GRASP_FUZZ AND NOT GRASP_BUILD_HOST)
  find_package(CURL REQUIRED)  # host/planner alone, for fuzz_llm_reply
endif()
if(GRASP_BUILD_HOST)
  find_package(CURL REQUIRED)
  if(NOT TARGET CLI11::CLI11)
    message(FATAL_ERROR "grasp-host needs CLI11 (Debian: libcli11-dev)")
  endif()
  include(GraspOpenCV)  # grasp::opencv, GRASP_OPENCV_HAVE_IMGCODECS
  # GRASP_WITH_TORCH (root cache var): ON = required, OFF = skip, AUTO = if found.
  string(TOUPPER "${GRASP_WITH_TORCH}" _grasp_torch)
  if(_grasp_torch STREQUAL "ON")
    find_package(Torch REQUIRED)
  elseif(_grasp_torch STREQUAL "AUTO")
    find_package(Torch QUIET)
  elseif(NOT _grasp_torch STREQUAL "OFF")
    message(FATAL_ERROR "GRASP_WITH_TORCH must be ON, OFF or AUTO, got '${GRASP_WITH_TORCH}'")
  endif()
endif()

if(GRASP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(GRASP_BUILD_BENCH)
  find_package(benchmark QUIET)
endif()
