# grasp_perception: detectors (embedded colour detector, GroundingDINO text side and
# post-processing), goal similarity, scene-state JSON. No Torch. Images and JPEG decoding are
# grasp::image (proto/image).
# grasp_kserve (kserve/): the KServe v2 detector's network edge (libcurl).
# grasp_gdino: the libtorch GroundingDINO backend, built only when Torch is found, and the plugin
# libgrasp_gdino.so made of it (grasp_gdino_plugin).


add_library(grasp_perception
  src/detector.cpp
  src/embedded_detector.cpp
  src/grey_background.cpp
  src/gdino_config.cpp
  src/gdino_image.cpp
  src/gdino_text.cpp
  src/kserve_gdino.cpp
  src/kserve_protocol.cpp
  src/scene_state.cpp
  src/similarity.cpp
  src/tokenizer.cpp
)
add_library(grasp::perception ALIAS grasp_perception)
target_include_directories(grasp_perception PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_perception
  PUBLIC grasp::proto grasp::image nlohmann_json::nlohmann_json
  PRIVATE grasp::proto_session grasp::opencv spdlog::spdlog)

add_subdirectory(kserve)

if(Torch_FOUND OR TORCH_FOUND)
  add_library(grasp_gdino src/gdino.cpp)
  add_library(grasp::gdino ALIAS grasp_gdino)
  target_link_libraries(grasp_gdino PUBLIC grasp::perception PRIVATE grasp::opencv ${TORCH_LIBRARIES})
  target_compile_options(grasp_gdino PRIVATE ${TORCH_CXX_FLAGS})
  # Torch's headers are noisy under -Wpedantic.
  target_compile_options(grasp_gdino PRIVATE -Wno-pedantic -Wno-unused-parameter)
  # Consumers (the CLI, tests) compile their GroundingDINO paths on this definition.
  target_compile_definitions(grasp_gdino INTERFACE GRASP_HAVE_TORCH=1)
  # The plugin grasp-host dlopen()s (package grasp-host-gdino): only grasp_gdino_plugin() is
  # exported; the static libraries inside stay private to it. It lands in build/lib/grasp, where
  # a grasp-host in build/bin (and a test in build/tests) looks first: <exe>/../lib/grasp.
  add_library(grasp_gdino_plugin MODULE src/gdino_plugin.cpp)
  target_link_libraries(grasp_gdino_plugin PRIVATE grasp::gdino)
  target_compile_definitions(grasp_gdino_plugin PRIVATE GRASP_VERSION="${PROJECT_VERSION}")
  target_link_options(grasp_gdino_plugin PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
  set_target_properties(grasp_gdino_plugin PROPERTIES OUTPUT_NAME grasp_gdino PREFIX lib
    CXX_VISIBILITY_PRESET hidden LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/grasp)
  message(STATUS "GroundingDINO backend: libtorch ${Torch_VERSION} (grasp_gdino, plugin libgrasp_gdino.so)")
else()
  message(STATUS "GroundingDINO backend: off (Torch not found or GRASP_WITH_TORCH=OFF)")
endif()
