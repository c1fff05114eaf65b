#!/usr/bin/env python3
"""Render a ppmcl JSON scene with Mitsuba 3, as an independent reference image (linear RGB EXR).

    tools/mitsuba-reference.py scenes/cornell-box.json -o /tmp/mitsuba-refs/cornell-box.exr --spp 1024

Mitsuba is a benchmark-only tool, never a build or test dependency of ppmcl. Install it in a
virtual environment outside the repository:

    python3 -m venv /work/venv-mitsuba && /work/venv-mitsuba/bin/pip install mitsuba numpy

Variants: `scalar_rgb` runs anywhere. `llvm_ad_rgb` (the default here, about 1.6x faster on
2 cores) needs a libLLVM that can select the `llvm.minimum` intrinsic Dr.Jit 1.5 emits: Debian
bookworm's libLLVM 14 and 15 abort with "LLVM ERROR: Cannot select ... fminimum", libLLVM 19
works. On Debian: `apt-get install -y libllvm19` (a system package for this script only, not
one of the project's installs); the script points Dr.Jit at it through DRJIT_LIBLLVM_PATH
when that file exists and the variable is unset.

What is translated, and how (docs/scene-format.md gives ppmcl's side):
  camera   perspective (thinlens where aperture_radius > 0), fov_axis "y", to_world look_at;
           hdrfilm with the same pixel filter (box by default: the pixel's average)
  diffuse  twosided(diffuse): ppmcl's Lambertian is two-sided, Mitsuba's one-sided
  mirror   conductor material "none" (no Fresnel, as ppmcl), specular_reflectance
  conductor roughconductor ggx, alpha = roughness, material "none"
  glass    dielectric int_ior = ior, specular_transmittance = tint on every refraction
  mesh     obj with face_normals (ppmcl's triangles are flat), to_world translate * scale
  quad     rectangle mapped onto corner + [0,1] edge1 + [0,1] edge2, normal edge1 x edge2;
           emission: an area emitter on that side; no material: a black bsdf (Mitsuba's
           default bsdf would reflect 50%)
  point    point emitter, intensity in W/sr
Sphere lights are refused: ppmcl's neither block nor reflect light, which Mitsuba cannot copy.
"""
import argparse
import json
import math
import os
import sys
import time

LIBLLVM_19 = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"


def fail(path, field, expected):
    sys.exit(f"{path}: {field}: {expected}")


def vector(values):
    return [float(v) for v in values]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def rgb(values):
    return {"type": "rgb", "value": vector(values)}


def mitsuba_depth(ppmcl_max_depth):
    """Mitsuba's max_depth counts path segments from the camera: 1 sees emitters, 2 adds direct
    light. ppmcl's max_depth counts a photon's surface interactions (photon.cl: the loop runs
    depth 0..max_depth-1, one intersection each), and a photon deposits at the diffuse surface
    where it ends, at a HitPoint the camera sees. The longest light path in a diffuse scene is
    therefore emitter -> x1 -> ... -> x_max_depth (the HitPoint) -> camera: max_depth surface
    vertices and max_depth + 1 segments. Direct light (the shadow ray at the HitPoint, x1 only)
    and emitters seen directly are shorter. So Mitsuba's max_depth is ppmcl's plus one. (Eye
    paths through mirrors and glass add their own specular depth in ppmcl, so for scenes with
    specular surfaces the two limits differ; light beyond 10 bounces is negligible there.)"""
    return ppmcl_max_depth + 1


def material_bsdf(material, path, name):
    kind = material.get("type")
    if kind == "diffuse":
        return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": rgb(material["albedo"])}}
    if kind == "mirror":
        return {"type": "conductor", "material": "none",
                "specular_reflectance": rgb(material.get("reflectance", [1, 1, 1]))}
    if kind == "conductor":
        roughness = float(material.get("roughness", 0))
        reflectance = rgb(material.get("reflectance", [1, 1, 1]))
        if roughness == 0:
            return {"type": "conductor", "material": "none", "specular_reflectance": reflectance}
        return {"type": "roughconductor", "distribution": "ggx", "alpha": roughness, "material": "none",
                "specular_reflectance": reflectance}
    if kind == "glass":
        return {"type": "dielectric", "int_ior": float(material.get("ior", 1.5)), "ext_ior": 1.0,
                "specular_transmittance": rgb(material.get("tint", [1, 1, 1]))}
    fail(path, f"materials.{name}.type", f"a type this script translates (diffuse, mirror, conductor, glass), not {kind!r}")


def quad_to_world(mi, corner, edge1, edge2):
    """Mitsuba's rectangle is [-1,1]^2 at z = 0 with normal +z; its columns map to half edges,
    the centre and the unit normal edge1 x edge2, so its front (emitting) side is ppmcl's."""
    normal = cross(edge1, edge2)
    length = math.sqrt(sum(c * c for c in normal))
    normal = [c / length for c in normal]
    centre = [corner[i] + 0.5 * (edge1[i] + edge2[i]) for i in range(3)]
    columns = [[0.5 * c for c in edge1], [0.5 * c for c in edge2], normal, centre]
    rows = [[columns[j][i] for j in range(4)] for i in range(3)] + [[0, 0, 0, 1]]
    return mi.ScalarTransform4f(rows)


def camera_sensor(mi, camera, path, spp):
    width, height = int(camera.get("width", 640)), int(camera.get("height", 480))
    filter_name = camera.get("filter", "box")
    if filter_name == "box":
        rfilter = {"type": "box"}
    elif filter_name == "tent":
        rfilter = {"type": "tent", "radius": 1.0}
    elif filter_name == "gaussian":
        # ppmcl cuts its sigma-0.5 gaussian at 1.5 pixels; Mitsuba's at 4 sigma (2 pixels).
        print("warning: Mitsuba's gaussian filter is cut at 2 pixels, ppmcl's at 1.5", file=sys.stderr)
        rfilter = {"type": "gaussian", "stddev": 0.5}
    else:
        fail(path, "camera.filter", "box, tent or gaussian")
    eye, target = vector(camera["eye"]), vector(camera["look_at"])
    sensor = {
        "type": "perspective",
        "fov_axis": "y",
        "fov": float(camera["fov_y"]),
        "to_world": mi.ScalarTransform4f().look_at(origin=eye, target=target, up=vector(camera.get("up", [0, 1, 0]))),
        "sampler": {"type": "independent", "sample_count": spp},
        "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": rfilter,
                 "pixel_format": "rgb", "component_format": "float32"},
    }
    aperture = float(camera.get("aperture_radius", 0))
    if aperture > 0:
        sensor["type"] = "thinlens"
        sensor["aperture_radius"] = aperture
        view = math.sqrt(sum((t - e) ** 2 for t, e in zip(target, eye)))
        sensor["focus_distance"] = float(camera.get("focus_distance", view))
    return sensor


def scene_dict(mi, scene, path, spp, integrator):
    directory = os.path.dirname(os.path.abspath(path))
    render = scene.get("render", {})
    depth = mitsuba_depth(int(render.get("max_depth", 10)))
    result = {
        "type": "scene",
        "integrator": {"type": integrator, "max_depth": depth},
        "sensor": camera_sensor(mi, scene["camera"], path, spp),
    }
    materials = scene.get("materials", {})
    bsdfs = {name: material_bsdf(m, path, name) for name, m in materials.items()}
    black = {"type": "diffuse", "reflectance": rgb([0, 0, 0])}
    for index, shape in enumerate(scene.get("shapes", [])):
        field = f"shapes[{index}]"
        kind = shape.get("type")
        bsdf = bsdfs[shape["material"]] if "material" in shape else black
        if kind == "sphere":
            entry = {"type": "sphere", "center": vector(shape["center"]), "radius": float(shape["radius"])}
        elif kind == "quad":
            entry = {"type": "rectangle",
                     "to_world": quad_to_world(mi, vector(shape["corner"]), vector(shape["edge1"]), vector(shape["edge2"]))}
            if "emission" in shape:
                entry["emitter"] = {"type": "area", "radiance": rgb(shape["emission"])}
        elif kind == "mesh":
            scale = shape.get("scale", 1)
            scale = vector(scale) if isinstance(scale, list) else [float(scale)] * 3
            translate = vector(shape.get("translate", [0, 0, 0]))
            entry = {"type": "obj", "filename": os.path.join(directory, shape["file"]), "face_normals": True,
                     "to_world": mi.ScalarTransform4f().translate(translate) @ mi.ScalarTransform4f().scale(scale)}
        else:
            fail(path, f"{field}.type", f"sphere, quad or mesh, not {kind!r}")
        entry["bsdf"] = bsdf
        result[f"shape_{index}"] = entry
    for index, light in enumerate(scene.get("lights", [])):
        if light.get("type") != "point":
            fail(path, f"lights[{index}].type", "point (ppmcl's sphere lights neither block nor reflect light, "
                 "which Mitsuba cannot copy)")
        result[f"light_{index}"] = {"type": "point", "position": vector(light["position"]),
                                    "intensity": rgb(light["intensity"])}
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", help="ppmcl JSON scene")
    parser.add_argument("-o", "--output", required=True, help="EXR to write (linear RGB)")
    parser.add_argument("--spp", type=int, default=1024, help="samples per pixel (default 1024)")
    parser.add_argument("--variant", default="llvm_ad_rgb", help="Mitsuba variant (default llvm_ad_rgb; scalar_rgb always runs)")
    parser.add_argument("--integrator", default="path", choices=["path", "ptracer"],
                        help="path (default) or ptracer (light tracing: caustics of point lights)")
    parser.add_argument("--seed", type=int, default=0, help="seed; images of different seeds are independent")
    parser.add_argument("--pass-spp", type=int, default=64, help="samples per pixel per render call (bounds memory)")
    args = parser.parse_args()

    if args.variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.exists(LIBLLVM_19):
        os.environ["DRJIT_LIBLLVM_PATH"] = LIBLLVM_19
    import mitsuba as mi
    import numpy as np

    mi.set_variant(args.variant)
    with open(args.scene) as f:
        scene = json.load(f)
    pass_spp = min(args.pass_spp, args.spp)
    passes = math.ceil(args.spp / pass_spp)
    loaded = mi.load_dict(scene_dict(mi, scene, args.scene, pass_spp, args.integrator))
    start = time.time()
    total = None
    for i in range(passes):
        # Every pass draws from its own seed; equal spp per pass, so the plain mean of the passes is
        # the box-filtered pixel mean over all samples.
        image = np.array(mi.render(loaded, seed=args.seed * 1_000_003 + i, spp=pass_spp), dtype=np.float64)
        total = image if total is None else total + image
    image = (total / passes).astype(np.float32)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    mi.Bitmap(image, mi.Bitmap.PixelFormat.RGB).write(args.output)
    print(f"{args.output}: {args.variant} {args.integrator} max_depth {mitsuba_depth(int(scene.get('render', {}).get('max_depth', 10)))}, "
          f"{passes * pass_spp} spp, {time.time() - start:.1f} s, mean {image.reshape(-1, 3).mean(axis=0)}")


if __name__ == "__main__":
    main()
