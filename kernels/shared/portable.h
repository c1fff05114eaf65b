/* Lets the shared headers compile both as OpenCL C 1.2 and as C++17.
 * On the host, float3/float4 are 16-byte aligned like cl_float3/cl_float4, so structs that
 * hold them have the same layout on both sides, and the handful of OpenCL built-ins the
 * shared math uses are provided with the same names. */
#ifndef PPMCL_PORTABLE_H
#define PPMCL_PORTABLE_H

#ifdef __OPENCL_VERSION__

#define GLOBAL __global
/* static: under C99's rules, which OpenCL C follows, a plain inline definition provides no
 * body to call where the compiler declines to inline it (at -cl-opt-disable, or a large
 * function), and the program fails to link. PoCL defines inline away, which hid this; clang
 * at -O0 shows it (tests/kernels/check_kernels_link.sh). Every helper function of the kernels
 * (not the __kernel entry points, which OpenCL C forbids to be static) is static inline for
 * the same reason. */
#define INLINE static inline
/* A rarely taken path kept out of its callers, so that they stay small enough to inline. */
#define OUT_OF_LINE static __attribute__((noinline))
#define MAKE_FLOAT3(x, y, z) ((float3)((x), (y), (z)))
#define XYZ(v) ((v).xyz)

#else /* C++ host */

#include <cmath>
#include <cstdint>
#include <cstring>

#define GLOBAL
#define INLINE inline
#define OUT_OF_LINE inline

typedef uint32_t uint;
typedef uint64_t ulong;

struct alignas(16) float3 {
    float x, y, z, unused;
};
struct alignas(16) float4 {
    float x, y, z, w;
};

#define MAKE_FLOAT3(x, y, z) (float3{(float)(x), (float)(y), (float)(z), 0.0f})
#define XYZ(v) (float3{(v).x, (v).y, (v).z, 0.0f})

inline float3 operator+(float3 a, float3 b) { return MAKE_FLOAT3(a.x + b.x, a.y + b.y, a.z + b.z); }
inline float3 operator-(float3 a, float3 b) { return MAKE_FLOAT3(a.x - b.x, a.y - b.y, a.z - b.z); }
inline float3 operator-(float3 a) { return MAKE_FLOAT3(-a.x, -a.y, -a.z); }
inline float3 operator*(float3 a, float3 b) { return MAKE_FLOAT3(a.x * b.x, a.y * b.y, a.z * b.z); }
inline float3 operator*(float3 a, float s) { return MAKE_FLOAT3(a.x * s, a.y * s, a.z * s); }
inline float3 operator*(float s, float3 a) { return a * s; }
inline float3 operator/(float3 a, float s) { return MAKE_FLOAT3(a.x / s, a.y / s, a.z / s); }
inline float dot(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline float3 cross(float3 a, float3 b) {
    return MAKE_FLOAT3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
inline float length(float3 a) { return std::sqrt(dot(a, a)); }
inline float3 normalize(float3 a) { return a / length(a); }
inline float3 fmin(float3 a, float3 b) {
    return MAKE_FLOAT3(std::fmin(a.x, b.x), std::fmin(a.y, b.y), std::fmin(a.z, b.z));
}
inline float3 fmax(float3 a, float3 b) {
    return MAKE_FLOAT3(std::fmax(a.x, b.x), std::fmax(a.y, b.y), std::fmax(a.z, b.z));
}
inline uint as_uint(float x) {
    uint u;
    std::memcpy(&u, &x, sizeof u);
    return u;
}
inline float as_float(uint u) {
    float x;
    std::memcpy(&x, &u, sizeof x);
    return x;
}
inline uint popcount(uint x) { return uint(__builtin_popcount(x)); }
using std::acos;
using std::atan2;
using std::cos;
using std::erf;
using std::exp;
using std::fabs;
using std::floor;
using std::fma;
using std::fmax;
using std::fmin;
using std::log;
using std::sin;
using std::sqrt;

#endif

#endif
