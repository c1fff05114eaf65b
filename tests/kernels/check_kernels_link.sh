#!/bin/sh
# The OpenCL program as a driver that does not inline sees it: clang (the one PoCL itself
# depends on) compiles kernels/ppmcl.cl and tests/kernels/unit_tests.cl as OpenCL C 1.2 at -O0,
# with warnings as errors: ppmcl.cl under four sets of the -D options kernel_options.cpp
# chooses from, the unit-test program under one.
# Under C99's inline rules a function left called but defined only `inline` becomes an
# external declaration with no body, and clBuildProgram fails to link on such a driver (PoCL
# defines inline away, so the renderer's own runs never show it). Any declaration other than
# an OpenCL built-in (mangled _Z...) or an LLVM intrinsic fails this check.
# usage: check_kernels_link.sh CLANG SOURCE_DIR WORK_DIR
set -eu
clang=$1
source=$2
work=$3
mkdir -p "$work"
# Every scene feature the host can switch on, read from the options it chooses from, so a new
# HAS_* is compiled here without a second list to keep.
features=$(grep -o '"HAS_[A-Z_]*"' "$source/host/device/kernel_options.cpp" | tr -d '"' | sort -u)
if [ -z "$features" ]; then
    echo "FAIL: no HAS_* options found in $source/host/device/kernel_options.cpp"
    exit 1
fi
every="$(printf -- '-D %s ' $features)-D MIN_PATH_WEIGHT=1e-4f"
failed=0
check() { # name, source file, a __kernel it must define, options
    name=$1
    file=$2
    entry=$3
    shift 3
    # __OPENCL_VERSION__ is the driver's to define (clang alone defines __OPENCL_C_VERSION__).
    if ! "$clang" -x cl -cl-std=CL1.2 -O0 -Werror -emit-llvm -S -Xclang -finclude-default-header -target spir64 \
        -D__OPENCL_VERSION__=120 -I "$source/kernels" -I "$source/tests/kernels" "$@" "$file" -o "$work/$name.ll"; then
        echo "FAIL $name: $file does not compile as OpenCL C 1.2 at -O0 (options: $*)"
        failed=1
        return
    fi
    # A file that compiled to nothing would pass the check below vacuously.
    if ! grep -q "^define.*@$entry(" "$work/$name.ll"; then
        echo "FAIL $name: no kernel $entry in the compiled program"
        failed=1
        return
    fi
    undefined=$(grep '^declare' "$work/$name.ll" | grep -v -e '@_Z' -e '@llvm\.' || true)
    if [ -n "$undefined" ]; then
        echo "FAIL $name: functions called but given no body at -O0 (make them static inline):"
        echo "$undefined" | sed 's/^/  /'
        failed=1
    else
        echo "ok $name: $(grep -c '^define' "$work/$name.ll") functions defined, none left undefined"
    fi
}
# shellcheck disable=SC2086
check fixed-per-photon "$source/kernels/ppmcl.cl" tracePhotons $every -D UPDATE_PER_PHOTON -D UPDATE_LOCKED \
    -D ACCUMULATE_DOUBLE -D COUNTING_UNIT -D DIRECT_BY_RAYS -D EYE_STACK_SIZE=16 -D STORE_ZERO_WEIGHT
# shellcheck disable=SC2086
check stochastic-batch "$source/kernels/ppmcl.cl" tracePhotons $every -D UPDATE_BATCH -D UPDATE_LOCKED -D EYE_STOCHASTIC \
    -D EYE_STACK_SIZE=2
# shellcheck disable=SC2086
check no-deposits "$source/kernels/ppmcl.cl" eyePass $every -D UPDATE_BATCH -D NO_DEPOSITS -D EYE_STACK_SIZE=4
check fewest-options "$source/kernels/ppmcl.cl" tracePhotons -D HAS_SPHERES -D UPDATE_PER_PHOTON -D EYE_STACK_SIZE=4 \
    -D MIN_PATH_WEIGHT=1e-4f
check unit-tests "$source/tests/kernels/unit_tests.cl" tracePhotons -D HAS_SPHERES -D HAS_PARALLELOGRAMS \
    -D HAS_EMISSION_CONES -D UPDATE_PER_PHOTON -D EYE_STACK_SIZE=4 -D MIN_PATH_WEIGHT=1e-4f
exit $failed
