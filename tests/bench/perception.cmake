# Perception benchmarks: build/<preset>/bench/bench_perception and, with Torch,
# bench_perception_gdino. Figures go to docs/PERFORMANCE.md § Perception.
if(TARGET grasp_perception)
  include(GraspOpenCV)
  grasp_add_bench(bench_perception SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_bench.cpp
                  LIBS grasp::perception grasp::opencv)
  if(TARGET bench_perception)
    target_include_directories(bench_perception PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/host/perception)
  endif()
endif()
if(TARGET grasp_gdino AND TARGET perception_tiny_gdino)
  grasp_add_bench(bench_perception_gdino SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_gdino_bench.cpp
                  LIBS grasp::gdino)
  if(TARGET bench_perception_gdino)
    target_compile_definitions(bench_perception_gdino PRIVATE GRASP_TINY_GDINO_DIR="${GRASP_TINY_GDINO_DIR}")
    add_dependencies(bench_perception_gdino perception_tiny_gdino)
  endif()
endif()
if(TARGET grasp_gdino AND TARGET perception_tiny_gdino AND TARGET grasp_kserve)
  grasp_add_bench(bench_perception_kserve SOURCES ${CMAKE_CURRENT_LIST_DIR}/perception_kserve_bench.cpp
                  LIBS grasp::kserve grasp::gdino grasp::test_support)
  if(TARGET bench_perception_kserve)
    target_compile_definitions(bench_perception_kserve PRIVATE GRASP_TINY_GDINO_DIR="${GRASP_TINY_GDINO_DIR}"
      GRASP_SYSTEM_PYTHON="${GRASP_SYSTEM_PYTHON}" GRASP_KSERVE_TWIN="${GRASP_KSERVE_TWIN}")
    add_dependencies(bench_perception_kserve perception_tiny_gdino)
  endif()
endif()
