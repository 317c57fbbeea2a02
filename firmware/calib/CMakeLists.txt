# grasp_calib: shelf-image -> gantry homography (normalized DLT) and its config section.
# Pure logic (Eigen + nlohmann-json), cross-builds for aarch64 so grasp-fw can use it.
add_library(grasp_calib src/homography.cpp src/place_slots.cpp)
add_library(grasp::calib ALIAS grasp_calib)
target_include_directories(grasp_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(grasp_calib PUBLIC grasp::proto grasp::proto_session Eigen3::Eigen nlohmann_json::nlohmann_json)
