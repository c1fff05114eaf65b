/* Texture lookups that the kernels and the host share: a surface's albedo at its texture
 * coordinates (u, v) (a constant, a checkerboard, or an image), and a mesh triangle's (u, v)
 * from its vertices' coordinates. The passes resolve the albedo once per hit and hand it to
 * the materials (kernels/shared/materials.h), which never see a texture.
 *
 * Texture coordinates: a quad's are its own parameters (point = corner + u edge1 + v edge2), a
 * sphere's are spherical (shared/geometry.h), a mesh triangle's interpolate its vertices'
 * (OBJ vt, PLY u v, glTF TEXCOORD_0; a textured mesh must have them). An image covers
 * [0, 1]^2 with v = 0 at its bottom row and repeats beyond. */
#ifndef PPMCL_TEXTURES_H
#define PPMCL_TEXTURES_H

#include "geometry.h"
#include "portable.h"
#include "types.h"

/* floor(x scale) for float x and scale, as if their product were exact: the rounded product
 * reaches an integer n from just below it, which the exact residual (fma) corrects, so a
 * check's boundary lies where u = n / scale exactly, as in a double computation. */
INLINE float checkIndex(float x, float scale) {
    float product = x * scale, index = floor(product);
    return index == product && fma(x, scale, -index) < 0.0f ? index - 1.0f : index;
}

INLINE float3 imageTexel(GLOBAL const TextureImage* image, GLOBAL const float4* texels, int x, int y) {
    x %= image->width;
    y %= image->height;
    if (x < 0) x += image->width;
    if (y < 0) y += image->height;
    return XYZ(texels[image->first + y * image->width + x]);
}

/* Bilinear between the four texels around (u, v), repeating: texel centres lie at
 * ((x + 0.5) / width, 1 - (y + 0.5) / height). */
INLINE float3 sampleImage(GLOBAL const TextureImage* image, GLOBAL const float4* texels, float u, float v) {
    u -= floor(u);
    v -= floor(v);
    float x = u * image->width - 0.5f, y = (1.0f - v) * image->height - 0.5f;
    float fx = floor(x), fy = floor(y), tx = x - fx, ty = y - fy;
    int x0 = (int)fx, y0 = (int)fy;
    float3 top = imageTexel(image, texels, x0, y0) * (1.0f - tx) + imageTexel(image, texels, x0 + 1, y0) * tx;
    float3 bottom = imageTexel(image, texels, x0, y0 + 1) * (1.0f - tx) + imageTexel(image, texels, x0 + 1, y0 + 1) * tx;
    return top * (1.0f - ty) + bottom * ty;
}

/* A diffuse or plastic surface's albedo at texture coordinates (u, v): the colour, a
 * checkerboard's (Mitsuba's: color where floor(u scale) + floor(v scale) is even, color1 where
 * it is odd), or an image's at (u color1.x, v color1.y) (its scale: repeats, or a mirrored v
 * where a negative one gives an image v = 0 at its top row, as Mitsuba's bitmap). Kernels
 * without textures (HAS_TEXTURES) read the colour alone. */
INLINE float3 materialAlbedo(GLOBAL const Material* m, float u, float v, GLOBAL const TextureImage* images,
                             GLOBAL const float4* texels) {
#if !defined(__OPENCL_VERSION__) || defined(HAS_TEXTURES)
    if (m->texture == TEXTURE_CHECKERBOARD) {
        float scale = m->color1.w;
        int parity = ((int)checkIndex(u, scale) + (int)checkIndex(v, scale)) & 1;
        return parity ? XYZ(m->color1) : XYZ(m->color);
    }
    if (m->texture == TEXTURE_IMAGE) return sampleImage(images + m->image, texels, u * m->color1.x, v * m->color1.y);
#endif
    return XYZ(m->color);
}

/* A mesh triangle's texture coordinates where it has them (replacing the barycentric u, v
 * that surfaceHit left). */
INLINE void meshTextureCoordinates(const Primitive* primitive, GLOBAL const TriangleUv* uvs, SurfaceHit* hit) {
    int index = (primitive->attributes >> PRIMITIVE_UV_SHIFT) - 1;
    if (primitive->type != PRIMITIVE_TRIANGLE || index < 0) return;
    GLOBAL const TriangleUv* uv = uvs + index;
    float b1 = hit->u, b2 = fmin(hit->v, 1.0f - hit->u), b0 = 1.0f - b1 - b2;
    float u = uv->uv01.x * b0 + uv->uv01.z * b1 + uv->uv2.x * b2;
    float v = uv->uv01.y * b0 + uv->uv01.w * b1 + uv->uv2.y * b2;
    hit->u = u;
    hit->v = v;
}

#endif
