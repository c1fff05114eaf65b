/* Where iteration `iteration` of a pixel looks: a point of the pixel's filter and of the lens,
 * Halton over the iterations (dimensions 2, 3, 5, 7), rotated per pixel by pixelRng's first
 * draws. The stochastic eye pass and the auxiliary pass take the same points, so an AOV is
 * anti-aliased as the image is. */
#ifndef PPMCL_PIXEL_SAMPLE_H
#define PPMCL_PIXEL_SAMPLE_H

#include "shared/camera.h"
#include "shared/optics.h"

/* The stream of a pixel's rotations, shared by the passes that look through it. */
static inline Rng pixelRotations(ulong seed, int pixel) { return rngCreate(seed ^ 0xE7E9A55UL, (ulong)pixel); }

/* Inlined so that each radical inverse divides by a constant base, which the compiler turns
 * into a multiplication: PoCL otherwise kept this a function of its own, dividing by a
 * variable (18 % of the stochastic eye pass's samples on sphere, docs/benchmarks.md). */
static inline __attribute__((always_inline)) void pixelSample(__global const Camera* camera, int pixel, uint iteration, Rng* pixelRng, float* rasterX, float* rasterY,
                        float* lensU, float* lensV) {
    int x = pixel % camera->width, y = pixel / camera->width;
    *rasterX = x + 0.5f + filterOffset(camera->filter, rotatedHalton(iteration, 2, rngNextFloat(pixelRng)));
    *rasterY = y + 0.5f + filterOffset(camera->filter, rotatedHalton(iteration, 3, rngNextFloat(pixelRng)));
    *lensU = rotatedHalton(iteration, 5, rngNextFloat(pixelRng));
    *lensV = rotatedHalton(iteration, 7, rngNextFloat(pixelRng));
}

#endif
