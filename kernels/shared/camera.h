/* Camera rays: a pixel filter sampled by importance, so every sample weighs 1, and a thin
 * lens focused on a plane. The eye pass places a sample at
 * (x + 0.5 + filterOffset(filter, u1), y + 0.5 + filterOffset(filter, u2)) and traces
 * cameraRay through it; the fixed eye pass uses the pixel centre and the lens centre. */
#ifndef PPMCL_CAMERA_H
#define PPMCL_CAMERA_H

#include "inverse_erf.h"
#include "optics.h"
#include "types.h"

/* Separable pixel filters, in pixels from the pixel centre:
 * box: 1 on [-0.5, 0.5) (the pixel itself; the reference images integrate this),
 * tent: 1 - |x| on [-1, 1],
 * gaussian: exp(-x^2 / (2 sigma^2)) with sigma = 0.5, cut at radius 1.5 (3 sigma). */
#define FILTER_BOX 0
#define FILTER_TENT 1
#define FILTER_GAUSSIAN 2

#define FILTER_TENT_RADIUS 1.0f
#define FILTER_GAUSSIAN_SIGMA 0.5f
#define FILTER_GAUSSIAN_RADIUS 1.5f

/* One axis of the filter: u in [0, 1) to an offset distributed as the filter (its exact
 * inverse CDF), so a pixel's estimate is the plain mean of its samples. */
INLINE float filterOffset(int filter, float u) {
    if (filter == FILTER_TENT) {
        /* Each half of the triangle has CDF (1 - |x|)^2 / 2 from its far end. */
        return u < 0.5f ? FILTER_TENT_RADIUS * (sqrt(2.0f * u) - 1.0f)
                        : FILTER_TENT_RADIUS * (1.0f - sqrt(2.0f * (1.0f - u)));
    }
    if (filter == FILTER_GAUSSIAN) {
        /* The truncated normal's CDF is linear in erf(x / (sigma sqrt 2)), which runs over
         * [-E, E] with E = erf(radius / (sigma sqrt 2)) = erf(3 / sqrt 2). */
        const float erfOfRadius = 0.99730020393674f;
        float x = FILTER_GAUSSIAN_SIGMA * 1.41421356237f * inverseErf(erfOfRadius * (2.0f * u - 1.0f));
        /* Rounding of E may reach a hair past the radius at u = 0. */
        return fmin(fmax(x, -FILTER_GAUSSIAN_RADIUS), FILTER_GAUSSIAN_RADIUS);
    }
    return u - 0.5f;
}

/* Shirley and Chiu's concentric map of [0, 1)^2 onto the unit disc: uniform, and it keeps
 * strata compact. Returns the point as (x, y). */
INLINE void concentricDisc(float u, float v, float* x, float* y) {
    float a = 2.0f * u - 1.0f, b = 2.0f * v - 1.0f;
    float radius, turns; /* the angle, in turns: an eighth of a turn is pi / 4 */
    if (a == 0.0f && b == 0.0f) {
        radius = 0.0f;
        turns = 0.0f;
    } else if (fabs(a) > fabs(b)) {
        radius = a;
        turns = 0.125f * (b / a);
    } else {
        radius = b;
        turns = 0.25f - 0.125f * (a / b);
    }
    float sine, cosine;
    sinCosOfTurns(turns, &sine, &cosine);
    *x = radius * cosine;
    *y = radius * sine;
}

/* The ray through raster point (rasterX, rasterY) in [0, width) x [0, height), row 0 at the
 * top (pixel (x, y) has its centre at (x + 0.5, y + 0.5)), from lens sample (lensU, lensV)
 * in [0, 1)^2. A pinhole (apertureRadius 0) ignores the lens sample. A thin lens starts the
 * ray at a uniform point of its disc and aims it at where the pinhole ray meets the plane of
 * focus, so that plane stays sharp and all else blurs in proportion to the aperture. */
INLINE void cameraRay(GLOBAL const Camera* camera, float rasterX, float rasterY, float lensU, float lensV,
                      float3* origin, float3* direction) {
    float ndcX = 2.0f * rasterX / camera->width - 1.0f;
    float ndcY = 1.0f - 2.0f * rasterY / camera->height;
    /* Its component along forward is 1: scaled by focusDistance it reaches the plane. */
    float3 pinhole = XYZ(camera->forward) + XYZ(camera->right) * ndcX + XYZ(camera->up) * ndcY;
    if (!(camera->apertureRadius > 0.0f)) {
        *origin = XYZ(camera->eye);
        *direction = normalize(pinhole);
        return;
    }
    float diskX, diskY;
    concentricDisc(lensU, lensV, &diskX, &diskY);
    float3 lensOffset = (XYZ(camera->lensRight) * diskX + XYZ(camera->lensUp) * diskY) * camera->apertureRadius;
    *origin = XYZ(camera->eye) + lensOffset;
    /* pinhole * focusDistance - lensOffset, divided by focusDistance so that a far focus does
     * not overflow the squared length (the loader bounds apertureRadius / focusDistance). */
    *direction = normalize(pinhole - lensOffset / camera->focusDistance);
}

#endif
