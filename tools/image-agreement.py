#!/usr/bin/env python3
"""Agreement of a render with a reference, and the reference's own noise (numpy; benchmark only).

    image-agreement.py mean OUT.exr A.exr B.exr
        the average of two independent renders of equal weight (the reference of 2N spp)
    image-agreement.py compare IMAGE.exr REFERENCE.exr [--noise A.exr B.exr] [--block 32]
                       [--roi x0,y0,x1,y1] [--difference DIFF.exr]
        relMSE (ppmcl's: mean over pixels and channels of (x - y)^2 / (y^2 + 0.01)), the mean
        deviation mean(x) / mean(y) - 1 per channel and of the luminance, and the blocks whose
        mean luminance deviates most. With --noise (the two halves of REFERENCE), the same
        figures between the halves, which say how much of the disagreement is the
        reference's noise.

EXR is read and written through Mitsuba's Bitmap (the venv of tools/mitsuba-reference.py).
"""
import argparse
import sys

import numpy as np

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 weights of linear RGB


def read(path):
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    image = np.array(mi.Bitmap(path), dtype=np.float64)
    if image.ndim != 3 or image.shape[2] < 3:
        sys.exit(f"{path}: expected an RGB image")
    return image[:, :, :3]


def write(path, image):
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    mi.Bitmap(image.astype(np.float32), mi.Bitmap.PixelFormat.RGB).write(path)


def rel_mse(image, reference):
    return float(np.mean((image - reference) ** 2 / (reference ** 2 + 0.01)))


def mean_deviation(image, reference):
    """Per channel and of the luminance: the relative difference of the image means (a units or
    emitter mismatch shows here, noise averages away)."""
    channels = image.reshape(-1, 3).mean(axis=0) / reference.reshape(-1, 3).mean(axis=0) - 1
    luminance = float((image @ LUMINANCE).mean() / (reference @ LUMINANCE).mean() - 1)
    return channels, luminance


def block_deviation(image, reference, block):
    """Relative deviation of each block's mean luminance; blocks of reference luminance under
    1 % of the image's mean (the black background) are masked out."""
    height, width = (reference.shape[0] // block) * block, (reference.shape[1] // block) * block

    def means(x):
        y = (x[:height, :width] @ LUMINANCE).reshape(height // block, block, width // block, block)
        return y.mean(axis=(1, 3))

    reference_means = means(reference)
    valid = reference_means > 0.01 * reference_means.mean()
    deviation = np.where(valid, means(image) / np.where(valid, reference_means, 1) - 1, np.nan)
    return deviation


def compare(args):
    image, reference = read(args.image), read(args.reference)
    if image.shape != reference.shape:
        sys.exit(f"{args.image} is {image.shape[1]}x{image.shape[0]}, {args.reference} {reference.shape[1]}x{reference.shape[0]}")
    noise = (read(args.noise[0]), read(args.noise[1])) if args.noise else None
    if args.roi:
        if len(args.roi) != 4:
            sys.exit("--roi: expected x0,y0,x1,y1")
        x0, y0, x1, y1 = args.roi
        if not (0 <= x0 <= x1 < image.shape[1] and 0 <= y0 <= y1 < image.shape[0]):
            sys.exit(f"--roi {x0},{y0},{x1},{y1}: expected x0,y0,x1,y1 (inclusive) inside the image")
        image, reference = image[y0:y1 + 1, x0:x1 + 1], reference[y0:y1 + 1, x0:x1 + 1]
        noise = tuple(n[y0:y1 + 1, x0:x1 + 1] for n in noise) if noise else None
        print(f"region x {x0}-{x1}, y {y0}-{y1} (block coordinates below are relative to it)")
    channels, luminance = mean_deviation(image, reference)
    deviation = block_deviation(image, reference, args.block)
    print(f"relMSE {rel_mse(image, reference):.6g}")
    print(f"mean deviation R {channels[0]:+.4%} G {channels[1]:+.4%} B {channels[2]:+.4%} luminance {luminance:+.4%}")
    print(f"block ({args.block}x{args.block} px) luminance deviation: RMS {np.sqrt(np.nanmean(deviation ** 2)):.4%}")
    if noise:
        a, b = noise
        noise_channels, noise_luminance = mean_deviation(a, b)
        noise_blocks = block_deviation(a, b, args.block)
        # Each half has twice the variance of their mean, REFERENCE: relMSE(A, B) is four times
        # the part of relMSE(image, REFERENCE) that REFERENCE's own noise contributes.
        print(f"reference halves: relMSE(A, B) {rel_mse(a, b):.6g} (REFERENCE's noise adds about "
              f"{rel_mse(a, b) / 4:.3g}); mean deviation luminance {noise_luminance:+.4%}; block RMS "
              f"{np.sqrt(np.nanmean(noise_blocks ** 2)):.4%} (REFERENCE's about half that)")
    order = np.argsort(-np.nan_to_num(np.abs(deviation)).ravel())[:args.worst]
    print(f"largest block deviations (x0-x1, y0-y1 pixels, row 0 at the top):")
    for index in order:
        row, column = divmod(int(index), deviation.shape[1])
        print(f"  x {column * args.block}-{(column + 1) * args.block - 1}, y {row * args.block}-{(row + 1) * args.block - 1}: "
              f"{deviation[row, column]:+.2%}")
    if args.difference:
        write(args.difference, image - reference)
        print(f"wrote {args.difference} (image - reference, linear)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    average = commands.add_parser("mean", help="average two renders")
    average.add_argument("output")
    average.add_argument("first")
    average.add_argument("second")
    check = commands.add_parser("compare", help="agreement of an image with a reference")
    check.add_argument("image")
    check.add_argument("reference")
    check.add_argument("--noise", nargs=2, metavar=("A", "B"), help="the reference's two independent halves")
    check.add_argument("--roi", type=lambda text: [int(v) for v in text.split(",")], metavar="x0,y0,x1,y1",
                       help="compare only this region (inclusive, row 0 at the top), as ppmcl compare --roi")
    check.add_argument("--block", type=int, default=32, help="block size in pixels (default 32)")
    check.add_argument("--worst", type=int, default=5, help="blocks to list (default 5)")
    check.add_argument("--difference", help="EXR to write image - reference to")
    args = parser.parse_args()
    if args.command == "mean":
        write(args.output, 0.5 * (read(args.first) + read(args.second)))
    else:
        compare(args)


if __name__ == "__main__":
    main()
