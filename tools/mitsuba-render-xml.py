#!/usr/bin/env python3
"""Render a Mitsuba 3 XML scene with Mitsuba 3 itself (linear RGB EXR): the reference that
tools/mitsuba-xml-compare.sh holds ppmcl's render of the same file against.

    tools/mitsuba-render-xml.py scenes/mitsuba/cornell-box.xml -o /tmp/refs/cornell-box.exr --spp 256

Benchmark only, never a build or test dependency: Mitsuba comes from PyPI into a venv outside
the repository (tools/mitsuba-reference.py says how, and which libLLVM its llvm variants need).
The scene's own integrator renders it; its $spp default is overridden by --spp.
"""
import argparse
import math
import os
import time

LIBLLVM_19 = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", help="Mitsuba 3 XML scene")
    parser.add_argument("-o", "--output", required=True, help="EXR to write (linear RGB)")
    parser.add_argument("--spp", type=int, default=256, help="samples per pixel (default 256)")
    parser.add_argument("--seed", type=int, default=0, help="seed; images of different seeds are independent")
    parser.add_argument("--variant", default=None,
                        help="Mitsuba variant (default llvm_ad_rgb where libLLVM 19 is installed, else scalar_rgb)")
    parser.add_argument("--pass-spp", type=int, default=16, help="samples per pixel per render call (bounds memory)")
    args = parser.parse_args()

    variant = args.variant or ("llvm_ad_rgb" if os.path.exists(LIBLLVM_19) else "scalar_rgb")
    if variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.exists(LIBLLVM_19):
        os.environ["DRJIT_LIBLLVM_PATH"] = LIBLLVM_19
    import mitsuba as mi
    import numpy as np

    mi.set_variant(variant)
    pass_spp = min(args.pass_spp, args.spp)
    passes = math.ceil(args.spp / pass_spp)
    scene = mi.load_file(args.scene, spp=pass_spp)
    start = time.time()
    total = None
    for i in range(passes):
        # Equal spp per pass, each from its own seed: the plain mean of the passes is the pixel mean.
        image = np.array(mi.render(scene, seed=args.seed * 1_000_003 + i, spp=pass_spp), dtype=np.float64)[:, :, :3]
        total = image if total is None else total + image
    image = (total / passes).astype(np.float32)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    mi.Bitmap(image, mi.Bitmap.PixelFormat.RGB).write(args.output)
    print(f"{args.output}: {variant}, {passes * pass_spp} spp, {time.time() - start:.1f} s, mean {image.reshape(-1, 3).mean(axis=0)}")


if __name__ == "__main__":
    main()
