cmake_minimum_required(VERSION 3.20)
project(ppmcl VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(OpenCL REQUIRED)
# Debian's OpenImageIOConfig.cmake names /usr/include/opencv4 (absent without libopencv-dev),
# so the library is found directly.
find_path(OIIO_INCLUDE_DIR OpenImageIO/imageio.h REQUIRED)
find_library(OIIO_LIBRARY OpenImageIO REQUIRED)
find_library(OIIO_UTIL_LIBRARY OpenImageIO_Util REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(assimp CONFIG REQUIRED) # Debian's libassimp-dev: PLY and glTF meshes
find_package(pugixml CONFIG REQUIRED) # Debian's libpugixml-dev: Mitsuba XML scenes
find_package(Threads REQUIRED)

# Kernel sources (and the headers they share with the host) are embedded in the binary,
# so ppmcl runs from any directory; the host resolves their #include lines itself.
file(GLOB_RECURSE PPMCL_KERNEL_FILES CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/kernels/*.cl ${CMAKE_SOURCE_DIR}/kernels/*.h)
set(PPMCL_EMBEDDED ${CMAKE_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${PPMCL_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR}/kernels -DOUTPUT=${PPMCL_EMBEDDED}
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${PPMCL_KERNEL_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernel sources")

option(PPMCL_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PPMCL_FUZZ "Build the libFuzzer harness over the scene loader (needs clang)" OFF)
if(PPMCL_SANITIZE OR PPMCL_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PPMCL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Scene model and loading: no OpenCL, so the fuzzer and the loader tests need nothing else.
add_library(ppmcl_scene STATIC
  host/scene/emission_guide.cpp
  host/scene/scene.cpp
  host/scene/scene_loader.cpp
  host/scene/scene_bytes.cpp
  host/scene/shape_loader.cpp
  host/scene/instances.cpp
  host/scene/light_loader.cpp
  host/scene/material_loader.cpp
  host/scene/texture_loader.cpp
  host/scene/transform.cpp
  host/scene/mesh_loader.cpp
  host/scene/assimp_mesh_loader.cpp
  host/scene/settings_table.cpp
  host/scene/mitsuba/mitsuba_xml.cpp
  host/scene/mitsuba/xml_reader.cpp
  host/scene/mitsuba/xml_transform.cpp
  host/scene/mitsuba/translate_sensor.cpp
  host/scene/mitsuba/translate_bsdfs.cpp
  host/scene/mitsuba/translate_shapes.cpp
  host/scene/mitsuba/translate_emitters.cpp
  host/scene/mitsuba/json_to_xml.cpp
  host/cli/units.cpp)
target_include_directories(ppmcl_scene PUBLIC ${CMAKE_SOURCE_DIR}/host ${CMAKE_SOURCE_DIR} ${OIIO_INCLUDE_DIR})
target_link_libraries(ppmcl_scene PUBLIC nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader pugixml::pugixml
                      ${OIIO_LIBRARY} ${OIIO_UTIL_LIBRARY} PRIVATE assimp::assimp)

add_library(ppmcl_core STATIC
  host/accel/bvh.cpp
  host/accel/kdtree.cpp
  host/device/opencl_context.cpp
  host/device/kernel_options.cpp
  host/device/tuning_cache.cpp
  host/device/disk_cache.cpp
  host/device/cache_directories.cpp
  host/render/radius_schedule.cpp
  host/render/reachability.cpp
  host/render/renderer.cpp
  host/render/replicas.cpp
  host/render/render_plan.cpp
  host/film/image.cpp
  host/film/metrics.cpp
  host/film/noise_estimate.cpp
  host/film/tev_protocol.cpp
  host/film/display_server.cpp
  host/util/atomic_file.cpp
  host/util/tcp_connection.cpp
  ${PPMCL_EMBEDDED})
target_include_directories(ppmcl_core PUBLIC ${CMAKE_SOURCE_DIR}/host ${CMAKE_SOURCE_DIR} ${OIIO_INCLUDE_DIR})
target_compile_definitions(ppmcl_core PUBLIC CL_HPP_TARGET_OPENCL_VERSION=120
                           CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)
target_link_libraries(ppmcl_core PUBLIC ppmcl_scene OpenCL::OpenCL ${OIIO_LIBRARY} ${OIIO_UTIL_LIBRARY}
                      Threads::Threads)

# Renders over several processes and machines (mpirun, srun): AUTO builds it where Debian's
# Open MPI (libopenmpi-dev) is found, ON insists, OFF leaves it out (a single process then).
set(PPMCL_MPI AUTO CACHE STRING "MPI for distributed renders: AUTO (if found), ON or OFF")
set(PPMCL_MPI_BUILT OFF)
if(NOT PPMCL_MPI STREQUAL "OFF")
  if(PPMCL_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
  else()
    find_package(MPI QUIET COMPONENTS CXX)
  endif()
  if(MPI_CXX_FOUND)
    set(PPMCL_MPI_BUILT ON)
  endif()
endif()
if(PPMCL_MPI_BUILT)
  target_sources(ppmcl_core PRIVATE host/distributed/mpi_exchange.cpp)
  target_link_libraries(ppmcl_core PRIVATE MPI::MPI_CXX)
else()
  target_sources(ppmcl_core PRIVATE host/distributed/no_mpi.cpp)
endif()
message(STATUS "ppmcl: MPI ${PPMCL_MPI_BUILT}")

add_executable(ppmcl host/cli/main.cpp host/cli/render_command.cpp host/cli/devices_command.cpp
               host/cli/info_command.cpp host/cli/compare_command.cpp host/cli/commands.cpp
               host/cli/bench_command.cpp host/cli/tune_command.cpp host/cli/convert_command.cpp host/cli/render_flags.cpp
               host/cli/gnuplot.cpp host/cli/farm_part.cpp host/cli/merge_command.cpp)
target_link_libraries(ppmcl PRIVATE ppmcl_core CLI11::CLI11)

# The Python module (python/ppmcl_module.cpp): `import ppmcl` with build/python on PYTHONPATH,
# or `pip install .` (pyproject.toml). Not under the sanitizers: their runtime would have to be
# preloaded into the Python interpreter.
option(PPMCL_PYTHON "Build the Python module if Python and pybind11 are found" ON)
set(PPMCL_PYTHON_BUILT OFF)
if(PPMCL_PYTHON AND NOT PPMCL_SANITIZE AND NOT PPMCL_FUZZ)
  # The module returns numpy arrays, and its tests run pytest: of the interpreters on PATH and
  # Debian's, the first that has both (else numpy), unless -DPython_EXECUTABLE names one.
  if(NOT Python_EXECUTABLE)
    find_program(PPMCL_PATH_PYTHON NAMES python3)
    foreach(wanted "numpy, pytest" "numpy")
      foreach(candidate ${PPMCL_PATH_PYTHON} /usr/bin/python3)
        if(NOT Python_EXECUTABLE AND EXISTS ${candidate})
          execute_process(COMMAND ${candidate} -c "import ${wanted}" RESULT_VARIABLE failed OUTPUT_QUIET ERROR_QUIET)
          if(NOT failed)
            set(Python_EXECUTABLE ${candidate})
          endif()
        endif()
      endforeach()
    endforeach()
  endif()
  find_package(Python COMPONENTS Interpreter Development)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(Python_FOUND AND pybind11_FOUND)
    # A shared module links the static libraries: their code must be position-independent.
    set_target_properties(ppmcl_scene ppmcl_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
    pybind11_add_module(ppmcl_python MODULE python/ppmcl_module.cpp)
    target_link_libraries(ppmcl_python PRIVATE ppmcl_core)
    set_target_properties(ppmcl_python PROPERTIES OUTPUT_NAME ppmcl LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
    if(SKBUILD)
      install(TARGETS ppmcl_python LIBRARY DESTINATION .)
    endif()
    set(PPMCL_PYTHON_BUILT ON)
  else()
    message(STATUS "ppmcl: the Python module is not built: it needs Python 3 with its headers, numpy and pybind11 "
                   "(Debian: apt-get install python3-dev python3-numpy pybind11-dev)")
  endif()
endif()

if(PPMCL_FUZZ)
  add_executable(fuzz_scene_loader tests/fuzz/fuzz_scene_loader.cpp)
  target_link_libraries(fuzz_scene_loader PRIVATE ppmcl_scene)
  target_link_options(fuzz_scene_loader PRIVATE -fsanitize=fuzzer)
endif()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
