cmake_minimum_required(VERSION 3.25)
project(grasp VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Language-conditioned grasping: Pi firmware + host perception/planning")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# What to build. The aarch64 preset builds proto/ + firmware/ and grasp-host with the embedded
# detector (no libtorch: Debian's libtorch-dev is not Multi-Arch co-installable; no OpenCV
# imgcodecs, see cmake/GraspOpenCV.cmake). experiments/ is native only.
option(GRASP_BUILD_FIRMWARE "Build firmware/ (grasp-fw)" ON)
option(GRASP_BUILD_HOST "Build host/ (grasp-host)" ON)
option(GRASP_BUILD_TESTS "Build unit + integration tests" ON)
option(GRASP_BUILD_BENCH "Build Google Benchmark programs under tests/bench" ON)
option(GRASP_FUZZ "Build libFuzzer harnesses (clang only)" OFF)
set(GRASP_WITH_TORCH "AUTO" CACHE STRING "GroundingDINO libtorch backend: ON, OFF or AUTO")
option(GRASP_SANITIZE "Build with ASan + UBSan" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(GraspHelpers)

if(GRASP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GRASP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRASP_FUZZ needs clang (use the 'fuzz' preset)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

include(GraspDependencies)
if(GRASP_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(proto)
if(GRASP_BUILD_FIRMWARE)
  add_subdirectory(firmware)
endif()
if(GRASP_BUILD_HOST)
  add_subdirectory(host)
elseif(GRASP_FUZZ)
  add_subdirectory(host/planner)  # the LLM-reply harness needs the planner, not the whole host
endif()
if(GRASP_BUILD_HOST AND GRASP_BUILD_FIRMWARE AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(experiments)
endif()
add_subdirectory(tests)
add_subdirectory(deploy)
