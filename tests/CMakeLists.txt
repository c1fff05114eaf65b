find_package(GTest REQUIRED)
include(GoogleTest)
# PoCL compiles each kernel variant once and keeps it here, so reruns do not recompile.
set(PPMCL_TEST_ENV "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache" "PPMCL_BINARY=$<TARGET_FILE:ppmcl>"
    "PPMCL_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
