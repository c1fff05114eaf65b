/* Float accumulation for OpenCL 1.2, which has integer atomics only: a compare-exchange
 * loop on the float's bits. The sum is exact up to float rounding in any order. */
#ifndef PPMCL_ATOMICS_H
#define PPMCL_ATOMICS_H

static inline void atomicAddFloat(volatile __global float* address, float value) {
    volatile __global uint* bits = (volatile __global uint*)address;
    union { uint bits; float value; } expected, desired;
    uint current = *bits;
    do {
        expected.bits = current;
        desired.value = expected.value + value;
        current = atomic_cmpxchg(bits, expected.bits, desired.bits);
    } while (current != expected.bits);
}

static inline void atomicAddFloat3(volatile __global float* components, float3 value) {
    atomicAddFloat(components + 0, value.x);
    atomicAddFloat(components + 1, value.y);
    atomicAddFloat(components + 2, value.z);
}

#ifdef ACCUMULATE_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable

static inline void atomicAddDouble(volatile __global ulong* address, double value) {
    ulong current = *address, expected;
    do {
        expected = current;
        current = atom_cmpxchg(address, expected, as_ulong(as_double(expected) + value));
    } while (current != expected);
}

static inline void atomicAddDouble3(volatile __global ulong* address, float3 value) {
    atomicAddDouble(address + 0, (double)value.x);
    atomicAddDouble(address + 1, (double)value.y);
    atomicAddDouble(address + 2, (double)value.z);
}
#endif

/* Adds to the HitPoint's batch sum in the widest precision the device offers. */
#define ADD_TO_BATCH_SUM(state, value) ADD_TO_BATCH_SUM_IMPL(state, value)
#ifdef ACCUMULATE_DOUBLE
#define ADD_TO_BATCH_SUM_IMPL(state, value) atomicAddDouble3((volatile __global ulong*)(state)->batchFluxBits, value)
#else
#define ADD_TO_BATCH_SUM_IMPL(state, value) atomicAddFloat3((volatile __global float*)(state)->batchFluxBits, value)
#endif

#endif
