# Microbenchmarks: figures for docs/benchmarks.md, never run by ctest.
add_executable(ppmcl_microbenchmarks microbenchmarks.cpp)
target_link_libraries(ppmcl_microbenchmarks PRIVATE ppmcl_core benchmark::benchmark)
