/* The data that crosses between host and device: one definition, used by both.
 * Every struct is a multiple of 16 bytes and holds float4 before scalars, so OpenCL C and
 * C++ lay it out identically (checked on the device by tests/test_kernels.cpp, StructLayout). */
#ifndef PPMCL_TYPES_H
#define PPMCL_TYPES_H

#include "portable.h"

/* Primitive kinds. A quad and a triangle share one parametrisation (corner, edge1, edge2)
 * and differ only in the barycentric domain, so they share one intersection routine. */
#define PRIMITIVE_SPHERE 0
#define PRIMITIVE_QUAD 1
#define PRIMITIVE_TRIANGLE 2
/* A placed copy of an instanced mesh, only in the scene tree's top level: a = its world box's
 * low corner, edge1 = the high one, attributes = the Instance's index, material = the mesh's. */
#define PRIMITIVE_INSTANCE 3

/* Material types; every pass dispatches on them in kernels/shared/materials.h alone. */
typedef enum {
    MATERIAL_DIFFUSE = 0,
    MATERIAL_MIRROR = 1,    /* a smooth conductor */
    MATERIAL_DIELECTRIC = 2, /* glass: smooth (roughness 0) or rough GGX */
    MATERIAL_CONDUCTOR = 3, /* rough metal: GGX microfacets (shared/microfacet.h) */
    MATERIAL_PLASTIC = 4    /* a diffuse base under a smooth dielectric coat */
} MaterialType;

/* Textures of a diffuse albedo (Material.texture): none (the colour), or a checkerboard over
 * the surface's (u, v) (materialAlbedo, kernels/shared/textures.h). */
#define TEXTURE_NONE 0
#define TEXTURE_CHECKERBOARD 1
#define TEXTURE_IMAGE 2 /* Material.image: a TextureImage's texels, bilinear, repeating */

#define LIGHT_POINT 0
#define LIGHT_SPHERE 1 /* a sphere light (lights[]), or an emitting sphere shape (isShape) */
#define LIGHT_QUAD 2 /* an emitting quad shape: area light on the side edge1 x edge2 faces */
#define LIGHT_SPOT 3 /* a point light within a cone (shared/lights.h) */
#define LIGHT_DIRECTIONAL 4 /* parallel light from infinitely far (shared/lights.h) */
#define LIGHT_ENVIRONMENT 5 /* constant radiance from every direction that leaves the scene */
#define LIGHT_MESH 6 /* an emitting mesh: its triangles (EmitterTriangle), sampled by area */

typedef struct {
    float4 a;     /* sphere: centre, w = radius; quad/triangle: corner (vertex 0) */
    float4 edge1; /* quad/triangle only */
    float4 edge2;
    int type;
    int material;
    int emitter; /* 0: emits nothing; else 1 + the index of its light (an emitting shape) */
    /* Bit 0 (PRIMITIVE_SMOOTH): a triangle with vertex normals (smooth shading),
     * octahedral-encoded in the bits of a.w, edge1.w and edge2.w (vertices 0, 1, 2:
     * shared/geometry.h); clear: flat. Above it: 1 + the index of its vertices' texture
     * coordinates in the TriangleUv array, or 0 (none: u, v are its barycentric coordinates). */
    int attributes;
} Primitive;

#define PRIMITIVE_SMOOTH 1
#define PRIMITIVE_UV_SHIFT 1

/* A placed copy of a mesh that several shapes share: 1,000 copies cost one mesh's triangles
 * and tree. The scene tree's top level holds one PRIMITIVE_INSTANCE per copy; a ray that
 * meets one is moved into the mesh's coordinates and walks the mesh's own tree
 * (traceRay, shared/geometry.h), the hit moved back (instancePrimitive). Affine maps as three
 * rows: xyz the linear part's row, w the translation. */
typedef struct {
    float4 toObject[3];
    float4 toWorld[3];
    int root; /* the mesh's tree in the nodes array (set when the scene's tree is built) */
    int mesh; /* Scene::instancedMeshes */
    int unused0, unused1;
} Instance;

/* A mesh triangle's texture coordinates at its vertices 0, 1, 2: (u0, v0, u1, v1), (u2, v2). */
typedef struct {
    float4 uv01;
    float4 uv2;
} TriangleUv;

/* An image texture: width x height texels from `first` in the texel array, row 0 at the top
 * (v = 1), linear RGB (sRGB images are decoded when loaded). */
typedef struct {
    int first;
    int width;
    int height;
    int unused;
} TextureImage;

typedef struct {
    float4 color; /* diffuse: albedo; mirror, conductor: reflectance (times the Fresnel term); dielectric: tint per transmission */
    /* Mirror, conductor: the complex index eta + i k per channel, relative to the outside,
     * where eta.w = 1 (a named metal); eta.w = 0: no Fresnel term, the colour is the reflectance. */
    float4 eta;
    float4 k;
    /* A checkerboard (texture TEXTURE_CHECKERBOARD): the albedo of its odd checks (color holds
     * the even ones'); w = its scale, the checks per unit of u and of v. An image
     * (TEXTURE_IMAGE): x, y the scale of u and of v before the lookup. */
    float4 color1;
    /* Plastic: xyz the coat's specular reflectance; w the base's diffuse normalisation
     * 1 / (ior^2 (1 - Fdr)), Fdr the coat's cosine-weighted reflectance from inside. */
    float4 coat;
    int type; /* a MaterialType */
    float ior; /* dielectric, plastic: inside over outside */
    float roughness; /* conductor, dielectric: the GGX alpha; 0 is smooth */
    int texture; /* diffuse, plastic: TEXTURE_NONE, TEXTURE_CHECKERBOARD or TEXTURE_IMAGE */
    int image;   /* TEXTURE_IMAGE: the index of its TextureImage */
    int unused0, unused1, unused2; /* a multiple of 16 bytes */
} Material;

typedef struct {
    float4 position; /* sphere light: centre, w = radius; quad light: corner */
    float4 power;    /* total emitted power in W (point light: 4 pi I) */
    float4 radiance; /* sphere and quad lights: emitted radiance P / (pi A); point light: intensity I */
    /* Emission guiding (point lights): per axis, -1 or +1 forces the sign of the direction's
     * component toward the box of all geometry when the light is outside that slab, 0 leaves
     * it free; w = the fraction of the sphere of directions left (2^-axes), by which the flux
     * is scaled so the estimate stays unbiased. (0, 0, 0, 1): no guiding. */
    float4 emissionSigns;
    /* A point light outside the bounding sphere of all geometry (xyz centre, w radius; w = 0
     * otherwise): its cone-sampled photons start where their ray enters that sphere, placed
     * from the sampled offset off the cone's axis rather than from the far light's position,
     * whose float coordinates could not aim a photon within a scene a million times smaller
     * than its distance. */
    float4 sceneSphere;
    /* Quad light: position is its corner, these its edges (the primitive's own). */
    float4 edge1, edge2;
    int type;
    float selectCdf; /* lights are chosen for emission in proportion to power */
    float selectProbability;
    /* Caustic guiding (point lights): the light's photons are drawn from the guided uniform
     * directions with probability uniformProbability, else from its cones
     * [firstCone, firstCone + coneCount) of the EmissionCone array. coneCount 0: no cones. */
    float uniformProbability;
    int firstCone;
    int coneCount;
    /* Where the light sees the whole scene in a cone smaller than its guided half-spaces: the
     * index of that cone (uniform in it replaces the uniform strategy), else -1. */
    int sceneCone;
    /* 1: the light is a shape of the scene (an emitting sphere or quad: in the BVH, so it
     * blocks photons and shadow rays and eye rays meet it there); 0: a light of its own (a
     * point light, or a sphere light that blocks nothing). */
    int isShape;
    /* Emitting mesh: its triangles [firstTriangle, firstTriangle + triangleCount) of the
     * EmitterTriangle array; position is its first vertex, position.w its total area. */
    int firstTriangle;
    int triangleCount;
    /* Environment: its latitude-longitude TextureImage (shared/environment.h), or -1: constant. */
    int image;
    int unused; /* a multiple of 16 bytes */
} Light;

/* A triangle of an emitting mesh, for photons and shadow rays to draw points of the mesh
 * uniformly by area: its first vertex (w: the mesh's cumulative area up to and including it,
 * over the total; the mesh's last is exactly 1) and its edges, whose cross product is the
 * emitting side (the winding's, as the triangle's own). */
typedef struct {
    float4 corner;
    float4 edge1;
    float4 edge2;
} EmitterTriangle;

/* A cone of directions from a point light around the bounding sphere of a specular shape,
 * where caustic photons start (Jensen's projection map, as cones). Every photon's flux is
 * divided by the density of all the light's strategies together (one-sample MIS with the
 * balance heuristic), so any choice of cones and probabilities leaves the image unbiased. */
typedef struct {
    float4 axis;           /* unit vector from the light to the sphere's centre */
    float4 centre;         /* the sphere's centre; w = its distance from the light */
    float oneMinusCosMax;  /* 1 - cos(half-angle), computed in double: small cones need it */
    float cosMax;
    float selectCdf;       /* cumulative over the light's strategies, uniform first */
    float density;         /* selection probability / solid angle (2 pi oneMinusCosMax) */
} EmissionCone;

/* Scene BVH, depth-first: an inner node's left child follows it, `next` is the right child,
 * and count = -1 - the axis it was split along (x, y, z: -1, -2, -3); a leaf (count >= 0)
 * holds primitives [next, next + count) of the reordered array. */
typedef struct {
    float lo[3];
    int next;
    float hi[3];
    int count;
} BvhNode;

/* HitPoint kd-tree: a complete binary tree (children of n are 2n+1, 2n+2) built by median
 * splits, so it needs no child links and can be walked without a stack. Bounds are those of
 * the HitPoint positions below; the largest current radius below lives in a separate array
 * refitted between batches. Leaves hold HitPoints [first, first + count). The node buffer
 * goes on after the 2 firstLeaf + 1 nodes with the HitPoints' positions (kdLeafPoints in
 * kdtree.h). */
typedef struct {
    float lo[3];
    int first;
    float hi[3];
    int count;
} KdNode;

/* One HitPoint of an eye pass (thesis §3): where an eye path met its first diffuse surface.
 * On a rough conductor too (materialHoldsHitPoints), where each deposit weighs the photon by
 * the material's response to its direction (materialResponse, kernels/shared/materials.h).
 * Its photons update the statistics states[state]: its own in the fixed eye pass (the
 * thesis' per-HitPoint statistics), its pixel's in the stochastic one (SPPM), where a new
 * HitPoint of the same pixel continues them every iteration. */
typedef struct {
    float4 position; /* w: the spawn offset of rays leaving it (the float error of its position) */
    float4 normal;   /* geometric normal turned toward the eye; w: the pixel's footprint radius here */
    float4 weight;   /* path throughput x hitPointWeight (diffuse: albedo / pi; glossy: reflectance) */
    float4 outgoing; /* xyz: toward the eye; w: 1 where the response depends on directions (glossy), else 0 */
    int pixel;
    int state;
    int material; /* whose materialResponse weighs each photon (kernels/shared/materials.h) */
    uint shadingNormal; /* octahedral (shared/geometry.h): the shading normal on the eye's side */
} HitPoint;

/* The progressive state of one HitPoint (fixed eye pass) or pixel (stochastic). Per-photon rule: count = photons accepted (k), and
 * the batch sum accumulates phi / R^2(k) (the invariant u = tau / R^2 of PPM-MATH.md), drained
 * on the device after every batch into per-HitPoint totals (kernels/batch.cl). Batch rule: count = photons accepted before this
 * batch, batchCount and the batch sum = M and tau_M of this batch, radius2 and flux = R^2 and
 * tau. The batch sum is in batchFluxBits: three IEEE doubles where the device has fp64 and
 * 64-bit atomics (ACCUMULATE_DOUBLE), else three floats in its first 12 bytes (a float sum of
 * 10^6 photons at one HitPoint loses about 0.1 %: tests/test_stability.cpp). 64 bytes, so
 * what a photon's update reads and writes (the sum, count, radius2) is one cache line. */
typedef struct {
    ulong batchFluxBits[4];
    float4 flux;
    uint count;
    uint batchCount;
    /* Batch rule: R^2. Per-photon rule: R0^2, by which the unit schedule R^2(k) / R0^2 is
     * scaled (0 until the statistics' first HitPoint sets it: their R0 may depend on it). */
    float radius2;
    /* 0, or 1 while a work-item updates the statistics under UPDATE_LOCKED
     * (kernels/hitpoint_update.h). */
    uint lock;
} HitPointState;

/* A thin-lens camera, whose rays kernels/shared/camera.h makes; apertureRadius 0 is the
 * pinhole (every ray from eye). */
typedef struct {
    float4 eye;       /* the lens centre */
    float4 forward;   /* unit */
    float4 right;     /* scaled by tan(fov/2) * aspect */
    float4 up;        /* scaled by tan(fov/2) */
    float4 lensRight; /* unit right and up: the lens disc's axes */
    float4 lensUp;
    int width;
    int height;
    int filter;           /* FILTER_BOX, FILTER_TENT or FILTER_GAUSSIAN (camera.h) */
    float apertureRadius; /* of the lens disc, scene units */
    float focusDistance;  /* along forward, from eye to the plane in focus */
    int unused0, unused1, unused2;
} Camera;

#endif
