/* An environment light (Light type LIGHT_ENVIRONMENT): constant radiance (Light.radiance), or a
 * latitude-longitude image (Light.image >= 0) scaled by it, Mitsuba's envmap convention: a
 * direction d has u = atan2(d.x, -d.z) / (2 pi) in [0, 1) and v = acos(d.y) / pi, the image's
 * row 0 at v = 0 (straight up). Each texel's radiance is constant over its patch of the sphere
 * (no filtering), so that the importance sampling below is exact: a row is drawn from the
 * marginal CDF of luminance x sin theta (the w of the `height` texels after the image), then a
 * texel from its row's CDF (the w of the image's own texels), then a point uniform in it. The
 * kernels and the host (its tests) share this. */
#ifndef PPMCL_ENVIRONMENT_H
#define PPMCL_ENVIRONMENT_H

#include "optics.h"
#include "portable.h"
#include "types.h"

INLINE int environmentTexelIndex(GLOBAL const TextureImage* image, float3 d, int* row) {
    float u = atan2(d.x, -d.z) * (0.5f / PI_F);
    if (u < 0.0f) u += 1.0f;
    float v = acos(fmin(fmax(d.y, -1.0f), 1.0f)) * (1.0f / PI_F);
    int x = (int)(u * image->width), y = (int)(v * image->height);
    x = x < image->width ? x : image->width - 1;
    y = y < image->height ? y : image->height - 1;
    *row = y;
    return image->first + y * image->width + x;
}

/* The radiance arriving from the direction d (a unit vector toward the sky). */
INLINE float3 environmentRadiance(GLOBAL const Light* light, GLOBAL const TextureImage* images, GLOBAL const float4* texels,
                                  float3 d) {
    if (light->image < 0) return XYZ(light->radiance);
    int row;
    return XYZ(texels[environmentTexelIndex(images + light->image, d, &row)]) * XYZ(light->radiance);
}

/* The index in [first, first + count) whose CDF interval (the w components, the last exactly 1)
 * holds u; u comes back rescaled to [0, 1) within it. */
INLINE int sampleCdf(GLOBAL const float4* cdf, int first, int count, float* u) {
    int low = first, high = first + count - 1;
    while (low < high) {
        int middle = (low + high) / 2;
        if (*u < cdf[middle].w) high = middle;
        else low = middle + 1;
    }
    float begin = low > first ? cdf[low - 1].w : 0.0f, end = cdf[low].w;
    *u = fmin(fmax((*u - begin) / fmax(end - begin, 1e-30f), 0.0f), 0.99999994f);
    return low;
}

/* A direction toward the sky drawn in proportion to luminance (constant: uniform over the
 * sphere), and its density per steradian. */
INLINE float3 sampleEnvironment(GLOBAL const Light* light, GLOBAL const TextureImage* images, GLOBAL const float4* texels,
                                float u1, float u2, float* density) {
    if (light->image < 0) {
        *density = 1.0f / (4.0f * PI_F);
        return sampleUniformSphere(u1, u2);
    }
    GLOBAL const TextureImage* image = images + light->image;
    int width = image->width, height = image->height, rows = image->first + width * height;
    int y = sampleCdf(texels, rows, height, &u2) - rows;
    int texel = sampleCdf(texels, image->first + y * width, width, &u1);
    int x = texel - image->first - y * width;
    float rowProbability = texels[rows + y].w - (y > 0 ? texels[rows + y - 1].w : 0.0f);
    float columnProbability = texels[texel].w - (x > 0 ? texels[texel - 1].w : 0.0f);
    float sinPhi, cosPhi, sinTheta, cosTheta;
    sinCosOfTurns(((float)x + u1) / (float)width, &sinPhi, &cosPhi);
    sinCosOfTurns(0.5f * ((float)y + u2) / (float)height, &sinTheta, &cosTheta); /* theta in [0, pi] */
    *density = sinTheta > 0.0f ? rowProbability * columnProbability * (float)(width * height) / (2.0f * PI_F * PI_F * sinTheta) : 0.0f;
    return MAKE_FLOAT3(sinTheta * sinPhi, cosTheta, -sinTheta * cosPhi);
}

#endif
