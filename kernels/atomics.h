/* Float accumulation for OpenCL 1.2, which has integer atomics only: a compare-exchange
 * loop on the float's bits. The sum is exact up to float rounding in any order. */
#ifndef PPMCL_ATOMICS_H
#define PPMCL_ATOMICS_H

inline void atomicAddFloat(volatile __global float* address, float value) {
    volatile __global uint* bits = (volatile __global uint*)address;
    union { uint bits; float value; } expected, desired;
    uint current = *bits;
    do {
        expected.bits = current;
        desired.value = expected.value + value;
        current = atomic_cmpxchg(bits, expected.bits, desired.bits);
    } while (current != expected.bits);
}

inline void atomicAddFloat3(volatile __global float4* address, float3 value) {
    volatile __global float* components = (volatile __global float*)address;
    atomicAddFloat(components + 0, value.x);
    atomicAddFloat(components + 1, value.y);
    atomicAddFloat(components + 2, value.z);
}

#endif
