# Imported targets are directory-scoped, so bring OpenCV into this scope too.
include(GraspOpenCV)

grasp_add_test(perception_test
  SOURCES similarity_test.cpp tokenizer_test.cpp gdino_text_test.cpp gdino_config_test.cpp
          scene_state_test.cpp embedded_detector_test.cpp gdino_image_test.cpp kserve_protocol_test.cpp
  LIBS grasp::perception grasp::opencv)
target_include_directories(perception_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# The tiny TorchScript GroundingDINO stand-in, generated at build time by make_tiny_gdino.py with
# Debian's python3-torch (explicitly /usr/bin/python3, not whatever python3 is on PATH), and the
# Triton model repository tools/export_groundingdino.py writes for it. The libtorch backend runs
# the model in-process; the kserve backend reaches it through tests/support/kserve_twin.py.
set(GRASP_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with torch, for the tiny test model")
execute_process(COMMAND ${GRASP_SYSTEM_PYTHON} -c "import torch"
                RESULT_VARIABLE _py_torch OUTPUT_QUIET ERROR_QUIET)
if(_py_torch EQUAL 0 AND NOT CMAKE_CROSSCOMPILING)
  set(_tiny_dir ${CMAKE_CURRENT_BINARY_DIR}/tiny_gdino)
  set(_tiny_outputs ${_tiny_dir}/tiny_gdino.pt ${_tiny_dir}/tiny_gdino_batch1.pt ${_tiny_dir}/tiny_gdino_missing_input.pt
                    ${_tiny_dir}/tiny_gdino_wrong_outputs.pt ${_tiny_dir}/vocab.txt ${_tiny_dir}/vocab_no_cls.txt)
  add_custom_command(OUTPUT ${_tiny_outputs}
    COMMAND ${GRASP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_gdino.py --out-dir ${_tiny_dir}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_tiny_gdino.py
    COMMENT "Generating the tiny TorchScript GroundingDINO stand-in")
  set(_export ${PROJECT_SOURCE_DIR}/tools/export_groundingdino.py)
  set(_triton_outputs ${_tiny_dir}/triton/tiny_gdino/config.pbtxt ${_tiny_dir}/triton/tiny_gdino/1/model.pt)
  # The canvas and text length of the in-process tests (80x48, L=16); a batch of up to 4.
  add_custom_command(OUTPUT ${_triton_outputs}
    COMMAND ${GRASP_SYSTEM_PYTHON} ${_export} --torchscript ${_tiny_dir}/tiny_gdino.pt
            --triton-repo ${_tiny_dir}/triton --model-name tiny_gdino --width 80 --height 48 --text-length 16
            --max-batch-size 4
    DEPENDS ${_export} ${_tiny_dir}/tiny_gdino.pt
    COMMENT "Writing the tiny model's Triton repository")
  # The default export canvas (1333x800) for bench_perception_kserve.
  set(_triton_bench ${_tiny_dir}/triton_bench/tiny_gdino/config.pbtxt)
  add_custom_command(OUTPUT ${_triton_bench}
    COMMAND ${GRASP_SYSTEM_PYTHON} ${_export} --torchscript ${_tiny_dir}/tiny_gdino.pt
            --triton-repo ${_tiny_dir}/triton_bench --model-name tiny_gdino --width 1333 --height 800
            --text-length 16
    DEPENDS ${_export} ${_tiny_dir}/tiny_gdino.pt
    COMMENT "Writing the tiny model's Triton repository at the default canvas (bench)")
  add_custom_target(perception_tiny_gdino DEPENDS ${_tiny_outputs} ${_triton_outputs} ${_triton_bench})
  set(GRASP_TINY_GDINO_DIR ${_tiny_dir} CACHE INTERNAL "tiny GroundingDINO fixtures (bench uses them too)")
  set(GRASP_KSERVE_TWIN ${PROJECT_SOURCE_DIR}/tests/support/kserve_twin.py CACHE INTERNAL "the KServe v2 twin")
  if(TARGET grasp_gdino)
    grasp_add_test(perception_gdino_test SOURCES gdino_test.cpp LIBS grasp::gdino)
    target_compile_definitions(perception_gdino_test PRIVATE GRASP_TINY_GDINO_DIR="${_tiny_dir}")
    add_dependencies(perception_gdino_test perception_tiny_gdino)
  endif()
  set(_kserve_libs grasp::kserve grasp::test_support)
  if(TARGET grasp_gdino)
    list(APPEND _kserve_libs grasp::gdino)  # the in-process result to compare with
  endif()
  # One ctest for the whole binary, not one per case: every process starts the twin (python3 +
  # torch import, seconds), so per-case processes would cost minutes.
  add_executable(perception_kserve_test kserve_detector_test.cpp)
  target_link_libraries(perception_kserve_test PRIVATE ${_kserve_libs} GTest::gtest GTest::gtest_main Threads::Threads)
  set_target_properties(perception_kserve_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME perception_kserve_test COMMAND perception_kserve_test --gtest_brief=1)
  set_tests_properties(perception_kserve_test PROPERTIES LABELS unit TIMEOUT 300)
  target_compile_definitions(perception_kserve_test PRIVATE GRASP_TINY_GDINO_DIR="${_tiny_dir}"
    GRASP_SYSTEM_PYTHON="${GRASP_SYSTEM_PYTHON}" GRASP_KSERVE_TWIN="${GRASP_KSERVE_TWIN}")
  add_dependencies(perception_kserve_test perception_tiny_gdino)
  # The exported config.pbtxt against the tiny model's real inputs and outputs.
  add_test(NAME perception_triton_export_test
    COMMAND ${GRASP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/triton_export_test.py --export ${_export}
            --model ${_tiny_dir}/tiny_gdino.pt --twin ${GRASP_KSERVE_TWIN})
  set_tests_properties(perception_triton_export_test PROPERTIES LABELS unit TIMEOUT 120)
else()
  message(WARNING "${GRASP_SYSTEM_PYTHON} cannot import torch: perception_gdino_test and perception_kserve_test "
                  "are not built")
endif()

# The C++ text masks and resize against verbatim copies of upstream GroundingDINO's own functions,
# run with Debian's python3-torch (needs no libtorch on the C++ side).
if(_py_torch EQUAL 0)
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
