#!/usr/bin/env python3
"""Writes scenes/textures/tiles.png: 256 x 256, 8-bit sRGB, a 4 x 4 grid of tiles in
different colours with grout lines and a shading ramp inside each tile, asymmetric in u and
in v, so that a mirrored or shifted lookup (v orientation, texel centres, repeat) shows up in
a comparison with another renderer. Needs numpy and a PNG writer: Mitsuba's Bitmap
(tools/mitsuba-reference.py's venv) or OpenImageIO's Python module.

    /work/venv-mitsuba/bin/python tools/make-floor-texture.py scenes/textures/tiles.png
"""
import sys

import numpy as np

SIZE, TILES = 256, 4


def tiles():
    rng = np.random.default_rng(11)
    tile = SIZE // TILES
    # Linear albedos of the tiles: a warm-to-cool range, every one in [0.1, 0.8].
    colours = rng.uniform(0.1, 0.8, size=(TILES, TILES, 3))
    colours[0, 0] = (0.8, 0.15, 0.1)  # a red tile at the image's top left marks the orientation
    y, x = np.mgrid[0:SIZE, 0:SIZE]
    ty, tx = y // tile, x // tile
    image = colours[ty, tx]
    # A ramp from each tile's top left (x 0.7) to its bottom right (x 1.1), fine detail for bilinear.
    ramp = 0.7 + 0.4 * ((x % tile) + (y % tile)) / (2 * tile)
    image = np.clip(image * ramp[..., None], 0, 1)
    grout = ((x % tile) < 3) | ((y % tile) < 3)
    image[grout] = 0.9
    return image


def to_srgb(linear):
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1 / 2.4) - 0.055)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: make-floor-texture.py OUT.png")
    pixels = np.round(to_srgb(tiles()) * 255).astype(np.uint8)
    try:
        import mitsuba as mi
        mi.set_variant("scalar_rgb")
        mi.Bitmap(pixels, mi.Bitmap.PixelFormat.RGB).write(sys.argv[1])
    except ImportError:
        import OpenImageIO as oiio
        out = oiio.ImageOutput.create(sys.argv[1])
        out.open(sys.argv[1], oiio.ImageSpec(SIZE, SIZE, 3, "uint8"))
        out.write_image(pixels)
        out.close()


if __name__ == "__main__":
    main()
