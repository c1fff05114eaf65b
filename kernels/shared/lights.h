/* The math of the spot and directional lights that the host (their power, for choosing
 * lights) and the kernels (their photons and shadow rays) share.
 *
 * A spot light (Mitsuba's `spot`) is a point light whose intensity I (W/sr, on its axis) is
 * scaled by a falloff: 1 within the beam angle, 0 beyond the cutoff angle, linear in the angle
 * between. Its Light holds the axis in edge1 (unit, w = cos cutoff) and in edge2 the cutoff
 * and beam angles (radians) and 1 - cos cutoff (computed in double on the host).
 *
 * A directional light sends irradiance E (W/m^2, on a plane facing it) along edge1 (unit, the
 * direction light travels) from infinitely far: its photons start on a disc facing it that
 * covers the bounding sphere of the scene (Light.sceneSphere), so each carries E pi R^2 / N.
 * A sun with an angular diameter is a disc of constant radiance L = E / (pi sin^2 theta)
 * (theta its angular radius) around -edge1: edge2 holds 1 - cos theta, the factor
 * 2 tan theta + 1 / cos theta by which its photons' disc outgrows R (so that tilted directions
 * still cover the scene), and L / E (0: a point-like sun, none of this). Photons and shadow
 * rays take directions uniform in its cone. A shadow ray's estimate L cos_receiver 2 pi
 * (1 - cos theta) is E cos_receiver / m, m = 1 - (1 - cos theta) / 2 the cone's mean cosine;
 * a photon crossing the disc facing the axis carries the disc's power times cos_axis / m, the
 * disc's projected area along its direction: either way E cos phi on a plane at phi, exactly. */
#ifndef PPMCL_LIGHTS_H
#define PPMCL_LIGHTS_H

#include "portable.h"
#include "types.h"

/* The spot's falloff for a direction at cos theta = cosine from its axis. */
INLINE float spotFalloff(GLOBAL const Light* light, float cosine) {
    float cutoff = light->edge2.x, beam = light->edge2.y;
    if (cosine <= light->edge1.w) return 0.0f; /* beyond the cutoff (the ramp below is 0 there too): no acos */
    float angle = acos(fmin(cosine, 1.0f));
    if (angle <= beam) return 1.0f;
    return fmax(0.0f, (cutoff - angle) / fmax(cutoff - beam, 1e-7f));
}

/* The weight of a photon's direction uniform in a sun's cone, at cos = cosine from its axis. */
INLINE float sunDirectionWeight(GLOBAL const Light* light, float cosine) {
    return cosine / (1.0f - 0.5f * light->edge2.x);
}

/* The weight of a shadow ray's direction uniform in a sun's cone (the receiver's cosine apart). */
INLINE float sunShadowRayWeight(GLOBAL const Light* light) { return 1.0f / (1.0f - 0.5f * light->edge2.x); }

/* The triangle of an emitting mesh that u in [0, 1) falls in, by bisection of the cumulative
 * areas: uniform by area. u comes back rescaled to [0, 1) within the triangle's share, so one
 * number both chooses the triangle and places the point (and keeps its stratification). */
INLINE int chooseEmitterTriangle(GLOBAL const EmitterTriangle* triangles, GLOBAL const Light* light, float* u) {
    int low = light->firstTriangle, high = light->firstTriangle + light->triangleCount - 1;
    while (low < high) {
        int middle = (low + high) / 2;
        if (*u < triangles[middle].corner.w) high = middle;
        else low = middle + 1;
    }
    float begin = low > light->firstTriangle ? triangles[low - 1].corner.w : 0.0f, end = triangles[low].corner.w;
    *u = fmin(fmax((*u - begin) / fmax(end - begin, 1e-30f), 0.0f), 0.99999994f);
    return low;
}

/* A point uniform on the triangle (corner, corner + edge1, corner + edge2). */
INLINE float3 sampleTriangle(float3 corner, float3 edge1, float3 edge2, float u1, float u2) {
    float root = sqrt(u1);
    return corner + edge1 * (root * (1.0f - u2)) + edge2 * (root * u2);
}

#endif
