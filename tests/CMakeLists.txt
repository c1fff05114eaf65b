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
ppmcl_test(test_bvh test_bvh.cpp)
ppmcl_test(test_instances test_instances.cpp)
ppmcl_test(test_auxiliary_images test_auxiliary_images.cpp)
ppmcl_test(test_noise_estimate test_noise_estimate.cpp)
ppmcl_test(test_kernels test_kernels.cpp)
ppmcl_test(test_camera test_camera.cpp)
ppmcl_test(test_materials test_materials.cpp)
ppmcl_test(test_textures test_textures.cpp)
ppmcl_test(test_dielectric test_dielectric.cpp)
ppmcl_test(test_plastic test_plastic.cpp)
ppmcl_test(test_mesh_lights test_mesh_lights.cpp)
ppmcl_test(test_mesh_files test_mesh_files.cpp)
ppmcl_test(test_image_textures test_image_textures.cpp)
ppmcl_test(test_sun_lights test_sun_lights.cpp)
ppmcl_test(test_environment_maps test_environment_maps.cpp)
ppmcl_test(test_shading_normals test_shading_normals.cpp)
ppmcl_test(test_lights test_lights.cpp)
ppmcl_test(test_render test_render.cpp)
ppmcl_test(test_references test_references.cpp)
ppmcl_test(test_cli test_cli.cpp)
ppmcl_test(test_stability test_stability.cpp LABEL stability)
add_dependencies(test_cli ppmcl)
# reportFailure (host/cli/commands.cpp) is tested in-process; the rest runs build/ppmcl.
ppmcl_test(test_errors test_errors.cpp ${CMAKE_SOURCE_DIR}/host/cli/commands.cpp)
target_link_libraries(test_errors PRIVATE CLI11::CLI11)
add_dependencies(test_errors ppmcl)
ppmcl_test(test_extent test_extent.cpp)
ppmcl_test(test_robustness_device test_robustness_device.cpp)
add_dependencies(test_robustness_device ppmcl)
ppmcl_test(test_atomic_file test_atomic_file.cpp)
ppmcl_test(test_robustness test_robustness.cpp)
target_link_libraries(test_robustness PRIVATE z)
add_dependencies(test_robustness ppmcl)
ppmcl_test(test_outputs test_outputs.cpp)
add_dependencies(test_outputs ppmcl)
ppmcl_test(test_sppm test_sppm.cpp)
ppmcl_test(test_mitsuba_xml test_mitsuba_xml.cpp)
add_dependencies(test_mitsuba_xml ppmcl)
ppmcl_test(test_mitsuba_xml_plugins test_mitsuba_xml_plugins.cpp)
ppmcl_test(test_display_server test_display_server.cpp)
add_dependencies(test_display_server ppmcl)
ppmcl_test(test_distributed test_distributed.cpp)
add_dependencies(test_distributed ppmcl)
if(PPMCL_MPI_BUILT)
  target_compile_definitions(test_distributed PRIVATE PPMCL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
ppmcl_test(test_farm_parts test_farm_parts.cpp ${CMAKE_SOURCE_DIR}/host/cli/farm_part.cpp)
add_dependencies(test_farm_parts ppmcl)

# The kernels as a driver that does not inline compiles them: clang at -O0, OpenCL C 1.2,
# warnings as errors, every call given a body (tests/kernels/check_kernels_link.sh). PoCL
# depends on clang-15, so wherever the tests can run it is installed; without it a test that
# fails says so.
find_program(PPMCL_CLANG NAMES clang-15 clang)
if(PPMCL_CLANG)
  add_test(NAME kernels_link_without_inlining
           COMMAND sh ${CMAKE_SOURCE_DIR}/tests/kernels/check_kernels_link.sh ${PPMCL_CLANG} ${CMAKE_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR}/kernels-link-check)
else()
  add_test(NAME kernels_link_without_inlining
           COMMAND sh -c "echo 'clang was not found: install clang-15 (PoCL depends on it: tools/install-dependencies.sh) and reconfigure'; exit 1")
endif()
set_tests_properties(kernels_link_without_inlining PROPERTIES LABELS unit)

# The Python module's pytest suite, against build/ppmcl. Where the module could not be built
# (no pybind11 or Python headers), a test that fails says so: a missing module is no pass.
# -DPPMCL_PYTHON=OFF leaves both out.
if(PPMCL_PYTHON_BUILT)
  add_test(NAME python_module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_SOURCE_DIR}/tests/python)
  set_tests_properties(python_module PROPERTIES
    ENVIRONMENT "${PPMCL_TEST_ENV};PYTHONPATH=${CMAKE_BINARY_DIR}/python;PPMCL_BINARY=$<TARGET_FILE:ppmcl>"
    LABELS unit)
elseif(PPMCL_PYTHON AND NOT PPMCL_SANITIZE AND NOT PPMCL_FUZZ)
  add_test(NAME python_module COMMAND sh -c "echo 'the Python module was not built: install python3-dev python3-numpy pybind11-dev (tools/install-dependencies.sh) and reconfigure'; exit 1")
  set_tests_properties(python_module PROPERTIES LABELS unit)
endif()
