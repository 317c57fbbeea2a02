# Imported targets are directory-scoped, so bring OpenCV into this scope too.
include(GraspOpenCV)

grasp_add_test(perception_test
  SOURCES similarity_test.cpp tokenizer_test.cpp gdino_text_test.cpp gdino_config_test.cpp
          scene_state_test.cpp embedded_detector_test.cpp gdino_image_test.cpp kserve_protocol_test.cpp
  LIBS grasp::perception grasp::opencv)
target_include_directories(perception_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The libtorch backend is tested against a tiny TorchScript model generated at build time
# with Debian's python3-torch (explicitly /usr/bin/python3, not whatever python3 is on PATH).
if(TARGET grasp_gdino)
  set(GRASP_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, for the tiny test model")
  execute_process(COMMAND ${GRASP_SYSTEM_PYTHON} -c "import torch"
                  RESULT_VARIABLE _py_torch OUTPUT_QUIET ERROR_QUIET)
  if(_py_torch EQUAL 0)
    set(_tiny_dir ${CMAKE_CURRENT_BINARY_DIR}/tiny_gdino)
    set(_tiny_outputs ${_tiny_dir}/tiny_gdino.pt ${_tiny_dir}/tiny_gdino_missing_input.pt
                      ${_tiny_dir}/tiny_gdino_wrong_outputs.pt ${_tiny_dir}/vocab.txt ${_tiny_dir}/vocab_no_cls.txt)
    add_custom_command(OUTPUT ${_tiny_outputs}
      COMMAND ${GRASP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_gdino.py --out-dir ${_tiny_dir}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_gdino.py
      COMMENT "Generating the tiny TorchScript GroundingDINO stand-in")
    add_custom_target(perception_tiny_gdino DEPENDS ${_tiny_outputs})
    set(GRASP_TINY_GDINO_DIR ${_tiny_dir} CACHE INTERNAL "tiny GroundingDINO fixtures (bench uses them too)")
    grasp_add_test(perception_gdino_test SOURCES gdino_test.cpp LIBS grasp::gdino)
    target_compile_definitions(perception_gdino_test PRIVATE GRASP_TINY_GDINO_DIR="${_tiny_dir}")
    add_dependencies(perception_gdino_test perception_tiny_gdino)
  else()
    message(WARNING "${GRASP_SYSTEM_PYTHON} cannot import torch: perception_gdino_test is not built")
  endif()
endif()

# The C++ text masks and resize against verbatim copies of upstream GroundingDINO's own functions,
# run with Debian's python3-torch (needs no libtorch on the C++ side).
set(GRASP_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, for the tiny test model")
execute_process(COMMAND ${GRASP_SYSTEM_PYTHON} -c "import torch"
                RESULT_VARIABLE _py_torch_upstream OUTPUT_QUIET ERROR_QUIET)
if(_py_torch_upstream EQUAL 0)
  grasp_add_test(perception_gdino_upstream_test SOURCES gdino_upstream_test.cpp LIBS grasp::perception)
  target_include_directories(perception_gdino_upstream_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(perception_gdino_upstream_test PRIVATE
    GRASP_SYSTEM_PYTHON="${GRASP_SYSTEM_PYTHON}"
    GRASP_UPSTREAM_CHECK="${CMAKE_CURRENT_SOURCE_DIR}/upstream_gdino_check.py")
else()
  message(WARNING "${GRASP_SYSTEM_PYTHON} cannot import torch: perception_gdino_upstream_test is not built")
endif()

# The embedded detector on the simulator's renders, when firmware/sim is in the build.
if(TARGET grasp_sim)
  grasp_add_test(perception_sim_frames_test SOURCES sim_frames_test.cpp sim_sorting_frames_test.cpp
    LIBS grasp::perception grasp::sim)
endif()
