// Host double-precision helpers for the tests' independent references: vectors, rays against
// planes and spheres, and the Fresnel reflectance of a smooth dielectric.
#pragma once
#include <array>
#include <cmath>

#include "kernels/shared/types.h"

namespace ppmcl::testing {

using dvec = std::array<double, 3>;

inline float4 f4(double x, double y, double z, double w = 0) { return float4{float(x), float(y), float(z), float(w)}; }
inline dvec d3(float4 v) { return {v.x, v.y, v.z}; }
inline double dotd(dvec a, dvec b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline dvec sub(dvec a, dvec b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline dvec add(dvec a, dvec b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline dvec scale(dvec a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline dvec crossd(dvec a, dvec b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
inline dvec unit(dvec a) { double l = std::sqrt(dotd(a, a)); return {a[0] / l, a[1] / l, a[2] / l}; }
inline dvec reflect(dvec d, dvec n) { return sub(d, scale(n, 2 * dotd(d, n))); }

// Unpolarised reflectance from the s and p amplitudes; eta = n_incident / n_transmitted,
// cosIncident >= 0. Total internal reflection gives 1 and leaves cosTransmitted at 0.
inline double referenceFresnel(double cosIncident, double eta, double* cosTransmitted = nullptr) {
    double sin2T = eta * eta * (1 - cosIncident * cosIncident);
    if (cosTransmitted) *cosTransmitted = 0;
    if (sin2T >= 1) return 1;
    double cosT = std::sqrt(1 - sin2T), n1 = 1, n2 = 1 / eta;
    if (cosTransmitted) *cosTransmitted = cosT;
    double rs = (n1 * cosIncident - n2 * cosT) / (n1 * cosIncident + n2 * cosT);
    double rp = (n2 * cosIncident - n1 * cosT) / (n2 * cosIncident + n1 * cosT);
    return 0.5 * (rs * rs + rp * rp);
}

// Snell refraction of unit d through a surface whose unit normal n faces the incident side.
inline dvec refract(dvec d, dvec n, double eta, double cosIncident, double cosTransmitted) {
    return unit(add(scale(d, eta), scale(n, eta * cosIncident - cosTransmitted)));
}

// Nearest positive distance to a sphere (the far side from inside), or INFINITY.
inline double raySphere(dvec origin, dvec direction, dvec centre, double radius, double tMin = 1e-9) {
    dvec oc = sub(origin, centre);
    double b = dotd(oc, direction), c = dotd(oc, oc) - radius * radius, disc = b * b - c;
    if (disc < 0) return INFINITY;
    double t0 = -b - std::sqrt(disc), t1 = -b + std::sqrt(disc);
    if (t0 > tMin) return t0;
    return t1 > tMin ? t1 : INFINITY;
}

// Distance to the plane y = height, or INFINITY when it is behind or parallel.
inline double rayPlaneY(dvec origin, dvec direction, double height) {
    double t = (height - origin[1]) / direction[1];
    return std::isfinite(t) && t > 0 ? t : INFINITY;
}

// The pinhole ray through the centre of pixel (x, y), as the eye pass makes it.
inline dvec pixelDirection(const Camera& camera, int x, int y) {
    double ndcX = 2.0 * (x + 0.5) / camera.width - 1, ndcY = 1 - 2.0 * (y + 0.5) / camera.height;
    dvec d;
    for (int c = 0; c < 3; ++c)
        d[c] = (&camera.forward.x)[c] + (&camera.right.x)[c] * ndcX + (&camera.up.x)[c] * ndcY;
    return unit(d);
}

} // namespace ppmcl::testing
