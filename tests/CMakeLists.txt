find_package(GTest REQUIRED)
include(GoogleTest)

# PoCL compiles each kernel variant once and keeps it here, so reruns do not recompile.
set(PPMCL_TEST_ENV "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache")

function(ppmcl_test name)
  cmake_parse_arguments(TEST "" "LABEL" "" ${ARGN})
  add_executable(${name} ${TEST_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ppmcl_core GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE PPMCL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                             PPMCL_BINARY="$<TARGET_FILE:ppmcl>")
  if(NOT TEST_LABEL)
    set(TEST_LABEL unit)
  endif()
  gtest_discover_tests(${name} PROPERTIES ENVIRONMENT "${PPMCL_TEST_ENV}" LABELS ${TEST_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

ppmcl_test(test_scene_loader test_scene_loader.cpp)
ppmcl_test(test_units test_units.cpp)
ppmcl_test(test_accel test_accel.cpp)
ppmcl_test(test_kernels test_kernels.cpp)
ppmcl_test(test_render test_render.cpp)
ppmcl_test(test_references test_references.cpp)
ppmcl_test(test_cli test_cli.cpp)
ppmcl_test(test_stability test_stability.cpp LABEL stability)
add_dependencies(test_cli ppmcl)
