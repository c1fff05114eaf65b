/* The scalars each pass takes, one struct per kernel passed by value, and the list of the
 * scene's buffers every tracing kernel takes first: one definition for the host that fills
 * them and the kernels that read them. The 64-bit fields come first and every struct is a
 * multiple of 16 bytes, so both sides lay them out alike (tests/test_kernels.cpp,
 * StructLayoutsAgreeWithTheHost). Buffers cannot travel inside a struct in OpenCL C 1.2:
 * they stay separate arguments, in the one order SCENE_BUFFERS gives both sides. */
#ifndef PPMCL_PASS_PARAMETERS_H
#define PPMCL_PASS_PARAMETERS_H

#include "estimator.h"
#include "portable.h"

/* The scene as the kernels see it, in argument order: X(element type, name). The kernels
 * expand it into parameters and a SceneView (kernels/scene_view.h), the host into its
 * buffers (host/render/scene_buffers.h). */
#define SCENE_BUFFERS(X)                                                                                  \
    X(Primitive, primitives)                                                                              \
    X(BvhNode, nodes)                                                                                     \
    X(Instance, instances)                                                                                \
    X(Material, materials)                                                                                \
    X(TriangleUv, triangleUvs)                                                                            \
    X(TextureImage, textureImages)                                                                        \
    X(float4, texels)                                                                                     \
    X(Light, lights)                                                                                      \
    X(EmitterTriangle, emitterTriangles)

typedef struct {
    ulong seed;
    uint iteration;         /* the stochastic eye pass's number (0 for the fixed pass) */
    uint capacity;          /* HitPoint slots the output holds */
    int maxDepth;
    int lightCount;
    float radiusFootprints; /* stochastic, auto R0: footprints per radius; 0: R0 is given */
    uint firstPixel;        /* the pixels [firstPixel, pixelEnd) this launch traces: a device's */
    uint pixelEnd;          /* share of an eye pass split over several (render/replicas.cpp) */
    uint unused0, unused1, unused2;
} EyePassParameters;

typedef struct {
    ScheduleTail schedule; /* with the radius2Table buffer: R^2(k) for R0 = 1 */
    ulong seed;
    ulong firstPhoton;     /* photon index -> random stream: the batch's first */
    uint photonCount;
    int maxDepth;
    int lightCount;
    int specularSphereCount;
    float causticBoost;
    int kdFirstLeaf;
    uint unused0, unused1;
} PhotonPassParameters;

typedef struct {
    ulong seed;
    ulong sampleIndex; /* which call: streams by (call, HitPoint) */
    uint hitPointCount;
    int lightCount;
    uint firstHitPoint; /* this launch's HitPoints: [firstHitPoint, hitPointCount) */
    uint unused;
} DirectLightParameters;

typedef struct {
    ulong seed;
    uint iteration; /* which of the pixel's filter and lens points (pixelSample) */
    int maxDepth;
    int lightCount;
    uint firstPixel, pixelEnd; /* this launch's pixels, as EyePassParameters' */
    uint unused;
} AuxiliaryParameters;

#endif
