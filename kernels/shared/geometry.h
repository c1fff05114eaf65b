/* Ray-primitive intersection and scene BVH traversal, shared by the eye, photon and direct
 * passes (and by host tests). Rays have unit directions; hits closer than tMin are ignored,
 * which with origins offset along the normal keeps rays off the surface they leave. */
#ifndef PPMCL_GEOMETRY_H
#define PPMCL_GEOMETRY_H

#include "optics.h"
#include "types.h"

#define NO_HIT 1e30f
#define BVH_STACK_SIZE 64
/* The builder keeps every leaf within this many levels of the root (host/accel/bvh.cpp):
 * a traversal defers at most one node per level, so the stack never overflows. */
#define BVH_MAX_DEPTH BVH_STACK_SIZE

/* Sphere: the distance is computed from the chord's midpoint (Hearn-Baker form, as in
 * pbrt-v4 and Ray Tracing Gems ch. 7), which stays accurate for rays starting far away. */
INLINE float intersectSphere(float3 center, float radius, float3 origin, float3 direction,
                             float tMin, float tMax) {
    float3 toOrigin = origin - center;
    float b = dot(toOrigin, direction);
    float3 chord = toOrigin - direction * b;
    float discriminant = radius * radius - dot(chord, chord);
    if (discriminant < 0.0f) return NO_HIT;
    float root = sqrt(discriminant);
    float q = b > 0.0f ? -b - root : -b + root;
    float c = dot(toOrigin, toOrigin) - radius * radius;
    float t0 = q != 0.0f ? c / q : 0.0f;
    float t1 = q;
    float near = fmin(t0, t1), far = fmax(t0, t1);
    if (near > tMin && near < tMax) return near;
    if (far > tMin && far < tMax) return far;
    return NO_HIT;
}

/* Moller-Trumbore on (corner, edge1, edge2); `triangle` selects u + v <= 1 over u, v <= 1. */
INLINE float intersectParallelogram(float3 corner, float3 edge1, float3 edge2, int triangle,
                                    float3 origin, float3 direction, float tMin, float tMax) {
    float3 p = cross(direction, edge2);
    float determinant = dot(edge1, p);
    if (determinant == 0.0f) return NO_HIT;
    float inverse = 1.0f / determinant;
    float3 s = origin - corner;
    float u = dot(s, p) * inverse;
    if (u < 0.0f || u > 1.0f) return NO_HIT;
    /* q scaled by 1 / determinant before the last dot: edge2 . q is a product of three
     * lengths, which overflows float for a quad 1e13 across; q / determinant is of order 1. */
    float3 q = cross(s, edge1) * inverse;
    float v = dot(direction, q);
    if (v < 0.0f || (triangle ? u + v > 1.0f : v > 1.0f)) return NO_HIT;
    float t = dot(edge2, q);
    return (t > tMin && t < tMax) ? t : NO_HIT;
}

INLINE float intersectPrimitive(GLOBAL const Primitive* primitive, float3 origin,
                                float3 direction, float tMin, float tMax) {
#if !defined(__OPENCL_VERSION__) || defined(HAS_SPHERES)
    if (primitive->type == PRIMITIVE_SPHERE)
        return intersectSphere(XYZ(primitive->a), primitive->a.w, origin, direction, tMin, tMax);
#endif
#if !defined(__OPENCL_VERSION__) || defined(HAS_PARALLELOGRAMS)
    return intersectParallelogram(XYZ(primitive->a), XYZ(primitive->edge1),
                                  XYZ(primitive->edge2), primitive->type == PRIMITIVE_TRIANGLE,
                                  origin, direction, tMin, tMax);
#else
    return NO_HIT;
#endif
}

/* Spawn offsets (after pbrt-v4's error bounds, section 6.8): a new ray leaves a surface from
 * its hit point moved along the normal by a bound on that point's float error, so the offset
 * follows the magnitudes at the hit point, never the size of the whole scene (a 1e5 wall
 * sphere or a kilometre floor must not push every ray metres off a 1 cm ball). The bound is
 * 2^-21 (8 ulps, a few roundings with margin) of the magnitudes the refined point is computed
 * from; SPAWN_MIN_OFFSET keeps it non-zero for a surface through the origin. */
#define SPAWN_RELATIVE_ERROR 4.76837158203125e-7f
#define SPAWN_MIN_OFFSET 1e-30f

INLINE float3 absolute3(float3 v) { return MAKE_FLOAT3(fabs(v.x), fabs(v.y), fabs(v.z)); }

/* Point on a sphere: the refined point is centre + (point - centre) r / |point - centre|. */
INLINE float sphereSpawnOffset(float3 centre, float radius, float3 point, float3 normal) {
    float3 magnitude = absolute3(point) + absolute3(centre) + MAKE_FLOAT3(radius, radius, radius);
    return fmax(SPAWN_RELATIVE_ERROR * dot(absolute3(normal), magnitude), SPAWN_MIN_OFFSET);
}

/* The spawn offset of a point on the plane of a quad or triangle (corner `anchor`).
 * The plane through the corner with the float normal tilts by the normal's rounding, an
 * error that grows with the distance from the corner. Per component, that rounding is a
 * few ulps of the cross product's terms: zero where they vanish, so an axis-aligned floor
 * a kilometre wide is exact and needs no offset beyond its coordinates' own. */
INLINE float parallelogramSpawnOffset(float3 anchor, float3 edge1, float3 edge2, float3 normal, float3 point) {
    float areaLength = length(cross(edge1, edge2));
    float3 crossTerms = MAKE_FLOAT3(fabs(edge1.y * edge2.z) + fabs(edge1.z * edge2.y),
                                    fabs(edge1.z * edge2.x) + fabs(edge1.x * edge2.z),
                                    fabs(edge1.x * edge2.y) + fabs(edge1.y * edge2.x)) / areaLength;
    float3 normalError = crossTerms + absolute3(normal);
    float3 magnitude = absolute3(point) + absolute3(anchor);
    return fmax(SPAWN_RELATIVE_ERROR * (dot(absolute3(normal), magnitude) + dot(normalError, absolute3(point - anchor))),
                SPAWN_MIN_OFFSET);
}

/* Unit normals in 32 bits (octahedral, Cigolle et al. 2014, "A survey of efficient
 * representations for independent unit vectors"): 16 bits per coordinate of the octahedron
 * folded onto a square, about 5e-5 rad apart, so a smooth triangle carries its three vertex
 * normals in the w components of its float4s without growing. */
INLINE float octahedralSign(float x) { return x >= 0.0f ? 1.0f : -1.0f; }

INLINE uint encodeOctahedral(float3 n) {
    float l1 = fabs(n.x) + fabs(n.y) + fabs(n.z);
    float x = n.x / l1, y = n.y / l1;
    if (n.z < 0.0f) {
        float folded = (1.0f - fabs(y)) * octahedralSign(x);
        y = (1.0f - fabs(x)) * octahedralSign(y);
        x = folded;
    }
    uint ux = (uint)(fmin(fmax(x * 0.5f + 0.5f, 0.0f), 1.0f) * 65535.0f + 0.5f);
    uint uy = (uint)(fmin(fmax(y * 0.5f + 0.5f, 0.0f), 1.0f) * 65535.0f + 0.5f);
    return ux | (uy << 16);
}

INLINE float3 decodeOctahedral(uint bits) {
    float x = (float)(bits & 0xFFFFu) * (2.0f / 65535.0f) - 1.0f;
    float y = (float)(bits >> 16) * (2.0f / 65535.0f) - 1.0f;
    float z = 1.0f - fabs(x) - fabs(y);
    float t = fmax(-z, 0.0f);
    x += x >= 0.0f ? -t : t;
    y += y >= 0.0f ? -t : t;
    return normalize(MAKE_FLOAT3(x, y, z));
}

/* The parameters (u, v) of a point on the plane of a quad or triangle, point = corner +
 * u edge1 + v edge2 (a triangle's barycentric coordinates of vertices 1 and 2), by least
 * squares on the two edges, clamped to [0, 1]: the point's rounding may leave it a little off. */
INLINE void parallelogramCoordinates(const Primitive* primitive, float3 point, float* u, float* v) {
    float3 edge1 = XYZ(primitive->edge1), edge2 = XYZ(primitive->edge2), d = point - XYZ(primitive->a);
    float d00 = dot(edge1, edge1), d01 = dot(edge1, edge2), d11 = dot(edge2, edge2);
    float d20 = dot(d, edge1), d21 = dot(d, edge2), denominator = d00 * d11 - d01 * d01;
    *u = denominator != 0.0f ? fmin(fmax((d11 * d20 - d01 * d21) / denominator, 0.0f), 1.0f) : 0.0f;
    *v = denominator != 0.0f ? fmin(fmax((d00 * d21 - d01 * d20) / denominator, 0.0f), 1.0f) : 0.0f;
}

/* A sphere's texture coordinates at the unit vector from its centre, in world axes (spheres
 * carry no rotation): u = phi / (2 pi), phi = atan2(z, x) in [0, 2 pi) about +y from +x
 * toward +z; v = theta / pi, theta the angle from +y. */
INLINE void sphereCoordinates(float3 normal, float* u, float* v) {
    float phi = atan2(normal.z, normal.x);
    if (phi < 0.0f) phi += 2.0f * PI_F;
    *u = fmin(phi * (0.5f / PI_F), 1.0f);
    *v = acos(fmin(fmax(normal.y, -1.0f), 1.0f)) * (1.0f / PI_F);
}

/* The shading normal at a point of a primitive: its vertex normals interpolated by the point's
 * barycentric coordinates on a smooth triangle, else the geometric normal; turned to the
 * geometric normal's side, so that inside and outside stay the geometry's. */
INLINE float3 shadingNormal(const Primitive* primitive, float3 point, float3 geometric) {
    if (!(primitive->attributes & PRIMITIVE_SMOOTH)) return geometric;
    float u, v;
    parallelogramCoordinates(primitive, point, &u, &v);
    v = fmin(v, 1.0f - u);
    float3 n = decodeOctahedral(as_uint(primitive->a.w)) * (1.0f - u - v) + decodeOctahedral(as_uint(primitive->edge1.w)) * u +
               decodeOctahedral(as_uint(primitive->edge2.w)) * v;
    float length2 = dot(n, n);
    if (!(length2 > 0.0f)) return geometric;
    n = n * (1.0f / sqrt(length2));
    return dot(n, geometric) < 0.0f ? -n : n;
}

/* Where a ray met a primitive, moved back onto its surface (the point origin + t direction
 * carries the error of t, which grows with the ray's length), with the outward geometric
 * normal and the spawn offset that clears the refined point's error. */
typedef struct {
    float3 point;
    float3 normal;  /* geometric, outward */
    float3 shading; /* shadingNormal: on the normal's side */
    float offset;
    /* Texture coordinates (parallelogramCoordinates, sphereCoordinates), computed where a
     * kernel has textures (HAS_TEXTURES; the host always), else 0. */
    float u, v;
} SurfaceHit;

INLINE SurfaceHit surfaceHit(const Primitive* primitive, float3 origin, float3 direction, float t) {
    SurfaceHit hit;
    float3 point = origin + direction * t;
    float3 anchor = XYZ(primitive->a);
    if (primitive->type == PRIMITIVE_SPHERE) {
        float radius = primitive->a.w;
        float3 fromCentre = point - anchor;
        float distance = length(fromCentre);
        hit.normal = distance > 0.0f ? fromCentre / distance : -direction;
        hit.point = anchor + hit.normal * radius;
        hit.offset = sphereSpawnOffset(anchor, radius, hit.point, hit.normal);
        hit.shading = hit.normal;
        hit.u = hit.v = 0.0f;
#if !defined(__OPENCL_VERSION__) || defined(HAS_TEXTURES)
        sphereCoordinates(hit.normal, &hit.u, &hit.v);
#endif
        return hit;
    }
    float3 edge1 = XYZ(primitive->edge1), edge2 = XYZ(primitive->edge2);
    float3 area = cross(edge1, edge2);
    hit.normal = area / length(area);
    hit.point = point - hit.normal * dot(point - anchor, hit.normal);
    hit.offset = parallelogramSpawnOffset(anchor, edge1, edge2, hit.normal, hit.point);
    hit.shading = shadingNormal(primitive, hit.point, hit.normal);
    hit.u = hit.v = 0.0f;
#if !defined(__OPENCL_VERSION__) || defined(HAS_TEXTURES)
    parallelogramCoordinates(primitive, hit.point, &hit.u, &hit.v);
#endif
    return hit;
}

/* Whether a ray that meets the primitive at t arrives on the side its normal faces, the side
 * an emitting shape emits from: edge1 x edge2 for a quad or triangle, outward for a sphere. */
INLINE int emitsToward(const Primitive* primitive, float3 origin, float3 direction, float t) {
    if (primitive->type == PRIMITIVE_SPHERE) return dot(direction, origin + direction * t - XYZ(primitive->a)) < 0.0f;
    return dot(direction, cross(XYZ(primitive->edge1), XYZ(primitive->edge2))) < 0.0f;
}

/* Slab test; returns the entry distance or NO_HIT. Infinite inverse components from axis
 * aligned rays are handled by IEEE arithmetic. */
INLINE float intersectBox(const GLOBAL float* lo, const GLOBAL float* hi, float3 origin,
                          float3 inverseDirection, float tMax) {
    float tx0 = (lo[0] - origin.x) * inverseDirection.x, tx1 = (hi[0] - origin.x) * inverseDirection.x;
    float ty0 = (lo[1] - origin.y) * inverseDirection.y, ty1 = (hi[1] - origin.y) * inverseDirection.y;
    float tz0 = (lo[2] - origin.z) * inverseDirection.z, tz1 = (hi[2] - origin.z) * inverseDirection.z;
    float enter = fmax(fmax(fmin(tx0, tx1), fmin(ty0, ty1)), fmax(fmin(tz0, tz1), 0.0f));
    float leave = fmin(fmin(fmax(tx0, tx1), fmax(ty0, ty1)), fmin(fmax(tz0, tz1), tMax));
    return enter <= leave ? enter : NO_HIT;
}

/* Instances are traced where the scene has them (HAS_INSTANCES), and always on the host. */
#if !defined(__OPENCL_VERSION__) || defined(HAS_INSTANCES)
#define TRACE_INSTANCES
#endif

/* An affine map of three rows (Instance): of a point, of a direction, and of a normal by the
 * inverse's transpose (given the inverse's rows). */
INLINE float3 transformPoint(GLOBAL const float4* rows, float3 p) {
    return MAKE_FLOAT3(dot(XYZ(rows[0]), p) + rows[0].w, dot(XYZ(rows[1]), p) + rows[1].w, dot(XYZ(rows[2]), p) + rows[2].w);
}
INLINE float3 transformVector(GLOBAL const float4* rows, float3 v) {
    return MAKE_FLOAT3(dot(XYZ(rows[0]), v), dot(XYZ(rows[1]), v), dot(XYZ(rows[2]), v));
}
INLINE float3 transformNormal(GLOBAL const float4* inverseRows, float3 n) {
    return XYZ(inverseRows[0]) * n.x + XYZ(inverseRows[1]) * n.y + XYZ(inverseRows[2]) * n.z;
}

/* Closest hit along the ray; returns t (NO_HIT if none), the primitive's index and the
 * instance it was met in (-1: a primitive of the scene itself). With `anyHit` it stops at
 * the first hit closer than tMax (shadow rays). A ray meeting an instance is moved into the
 * mesh's coordinates unnormalised, so that t is the same on both sides. */
INLINE float traceRay(GLOBAL const BvhNode* nodes, GLOBAL const Primitive* primitives, GLOBAL const Instance* instances,
                      float3 origin, float3 direction, float tMin, float tMax, int anyHit,
                      int* hitPrimitive, int* hitInstance) {
    float3 inverseDirection = MAKE_FLOAT3(1.0f / direction.x, 1.0f / direction.y, 1.0f / direction.z);
    int stack[BVH_STACK_SIZE];
    int stackSize = 0;
    int node = 0;
    float closest = tMax;
    *hitPrimitive = -1;
    *hitInstance = -1;
    if (intersectBox(nodes[0].lo, nodes[0].hi, origin, inverseDirection, closest) == NO_HIT) return NO_HIT;
#ifdef TRACE_INSTANCES
    /* Within an instance's tree: which instance, the world ray to return to, and where the
     * top level resumes once the instance's tree is done (its leaf, the primitive after the
     * instance, and the stack depth the instance's walk began at). */
    int instance = -1, resumeLeaf = 0, resumeAt = -1, instanceStackBase = 0;
    float3 worldOrigin = origin, worldDirection = direction, worldInverse = inverseDirection;
#else
    (void)instances;
#endif
    for (;;) {
        GLOBAL const BvhNode* current = nodes + node;
        if (current->count >= 0) { /* a leaf; interior nodes hold -1 - their split axis */
            int i = current->next, entered = 0;
#ifdef TRACE_INSTANCES
            if (resumeAt >= 0 && instance < 0) {
                i = resumeAt;
                resumeAt = -1;
            }
#endif
            for (; i < current->next + current->count; ++i) {
#ifdef TRACE_INSTANCES
                if (primitives[i].type == PRIMITIVE_INSTANCE) {
                    GLOBAL const Instance* placed = instances + primitives[i].attributes;
                    float3 objectOrigin = transformPoint(placed->toObject, worldOrigin);
                    float3 objectDirection = transformVector(placed->toObject, worldDirection);
                    float3 objectInverse = MAKE_FLOAT3(1.0f / objectDirection.x, 1.0f / objectDirection.y, 1.0f / objectDirection.z);
                    int root = placed->root;
                    if (intersectBox(nodes[root].lo, nodes[root].hi, objectOrigin, objectInverse, closest) == NO_HIT) continue;
                    instance = primitives[i].attributes;
                    resumeLeaf = node;
                    resumeAt = i + 1;
                    instanceStackBase = stackSize;
                    origin = objectOrigin;
                    direction = objectDirection;
                    inverseDirection = objectInverse;
                    node = root;
                    entered = 1;
                    break;
                }
#endif
                float t = intersectPrimitive(primitives + i, origin, direction, tMin, closest);
                if (t < closest) {
                    closest = t;
                    *hitPrimitive = i;
#ifdef TRACE_INSTANCES
                    *hitInstance = instance;
#endif
                    if (anyHit) return t;
                }
            }
            if (entered) continue;
        } else {
            /* Both children's boxes are tested here: the nearer one the ray enters is visited
             * next, the other deferred only if the ray enters it too. Every node reached is
             * one the ray enters, so there are fewer trips round the loop than when each node
             * tests its own box: on PoCL, a quarter less eye-pass trace time on a 1M-triangle
             * terrain than visiting by the split axis (docs/benchmarks.md, "Big meshes"). */
            int nearChild = node + 1, farChild = current->next;
            float nearEntry = intersectBox(nodes[nearChild].lo, nodes[nearChild].hi, origin, inverseDirection, closest);
            float farEntry = intersectBox(nodes[farChild].lo, nodes[farChild].hi, origin, inverseDirection, closest);
            if (farEntry < nearEntry) {
                int swap = nearChild; nearChild = farChild; farChild = swap;
                float swapEntry = nearEntry; nearEntry = farEntry; farEntry = swapEntry;
            }
            if (nearEntry != NO_HIT) {
                if (farEntry != NO_HIT && stackSize < BVH_STACK_SIZE) stack[stackSize++] = farChild;
                node = nearChild;
                continue;
            }
        }
#ifdef TRACE_INSTANCES
        if (instance >= 0 && stackSize == instanceStackBase) {
            /* The instance's tree is done: back to the world ray, after the instance in its leaf. */
            origin = worldOrigin;
            direction = worldDirection;
            inverseDirection = worldInverse;
            instance = -1;
            node = resumeLeaf;
            continue;
        }
#endif
        if (stackSize == 0) break;
        node = stack[--stackSize];
    }
    return *hitPrimitive >= 0 ? closest : NO_HIT;
}

/* A primitive of an instance's mesh placed in the world, for the code after a hit (surfaceHit,
 * texture coordinates, emission): a private copy, its corner and edges moved, its vertex
 * normals turned by the inverse transpose. */
INLINE Primitive instancePrimitive(GLOBAL const Primitive* object, GLOBAL const Instance* instance) {
    Primitive world = *object;
    float3 a = transformPoint(instance->toWorld, XYZ(object->a));
    float3 edge1 = transformVector(instance->toWorld, XYZ(object->edge1));
    float3 edge2 = transformVector(instance->toWorld, XYZ(object->edge2));
    world.a.x = a.x; world.a.y = a.y; world.a.z = a.z;
    world.edge1.x = edge1.x; world.edge1.y = edge1.y; world.edge1.z = edge1.z;
    world.edge2.x = edge2.x; world.edge2.y = edge2.y; world.edge2.z = edge2.z;
    if (object->attributes & PRIMITIVE_SMOOTH) {
        world.a.w = as_float(encodeOctahedral(normalize(transformNormal(instance->toObject, decodeOctahedral(as_uint(object->a.w))))));
        world.edge1.w = as_float(encodeOctahedral(normalize(transformNormal(instance->toObject, decodeOctahedral(as_uint(object->edge1.w))))));
        world.edge2.w = as_float(encodeOctahedral(normalize(transformNormal(instance->toObject, decodeOctahedral(as_uint(object->edge2.w))))));
    }
    return world;
}

/* Squared distance from a point to an axis-aligned box (0 inside). */
INLINE float pointBoxDistance2(float3 p, const GLOBAL float* lo, const GLOBAL float* hi) {
    float dx = fmax(fmax(lo[0] - p.x, p.x - hi[0]), 0.0f);
    float dy = fmax(fmax(lo[1] - p.y, p.y - hi[1]), 0.0f);
    float dz = fmax(fmax(lo[2] - p.z, p.z - hi[2]), 0.0f);
    return dx * dx + dy * dy + dz * dz;
}

#endif
