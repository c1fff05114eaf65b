#!/usr/bin/env python3
"""Writes a benchmark scene for big meshes: a procedural terrain (a height field of about a
million triangles, with smooth vertex normals) under a glass ball and a point light.

    tools/make-terrain.py DIRECTORY [--grid N]

writes DIRECTORY/terrain.obj and DIRECTORY/terrain.json (render the JSON). N vertices per
side make 2 (N - 1)^2 triangles; the default 708 makes 999,698. Nothing here is committed:
the mesh is some 70 MB of text, remade in seconds.
"""
import argparse
import math
import os
import random

SIZE = 20.0  # metres across, centred on the origin


def height_field(grid, seed=5):
    """Sums octaves of randomly oriented sine ridges (a cheap fractal that needs no noise
    library): rolling hills of about a metre with finer ripples, the same for every run."""
    rng = random.Random(seed)
    waves = []
    amplitude, frequency = 0.45, 0.35
    for _ in range(7):
        for _ in range(3):
            angle = rng.uniform(0, 2 * math.pi)
            waves.append((amplitude, frequency * math.cos(angle), frequency * math.sin(angle), rng.uniform(0, 2 * math.pi)))
        amplitude *= 0.5
        frequency *= 2.1
    step = SIZE / (grid - 1)
    coordinates = [-SIZE / 2 + step * i for i in range(grid)]
    heights = []
    for z in coordinates:
        row = []
        for x in coordinates:
            row.append(sum(a * math.sin(fx * x + fz * z + phase) for a, fx, fz, phase in waves))
        heights.append(row)
    return coordinates, heights, step


def write_mesh(path, grid):
    coordinates, heights, step = height_field(grid)
    last = grid - 1
    with open(path, "w") as out:
        out.write("# a %d x %d height field, %d triangles (tools/make-terrain.py)\n" % (grid, grid, 2 * last * last))
        for j, z in enumerate(coordinates):
            row = heights[j]
            out.write("".join("v %.5f %.5f %.5f\n" % (x, row[i], z) for i, x in enumerate(coordinates)))
        for j in range(grid):
            lines = []
            for i in range(grid):
                # Central differences (one-sided at the border) of the height give the normal.
                dx = (heights[j][min(i + 1, last)] - heights[j][max(i - 1, 0)]) / (step * (min(i + 1, last) - max(i - 1, 0)))
                dz = (heights[min(j + 1, last)][i] - heights[max(j - 1, 0)][i]) / (step * (min(j + 1, last) - max(j - 1, 0)))
                length = math.sqrt(dx * dx + 1 + dz * dz)
                lines.append("vn %.5f %.5f %.5f\n" % (-dx / length, 1 / length, -dz / length))
            out.write("".join(lines))
        for j in range(last):
            lines = []
            for i in range(last):
                a = j * grid + i + 1  # OBJ indices start at 1
                b, c, d = a + 1, a + grid + 1, a + grid
                # Counter-clockwise seen from above (+y): the normals point up.
                lines.append("f %d//%d %d//%d %d//%d\n" % (a, a, d, d, c, c))
                lines.append("f %d//%d %d//%d %d//%d\n" % (a, a, c, c, b, b))
            out.write("".join(lines))
    # The ball rests 0.1 m above the highest ground within 1.2 m of the centre.
    return max(heights[j][i] for j, z in enumerate(coordinates) for i, x in enumerate(coordinates)
               if x * x + z * z <= 1.44), heights[grid // 2][grid // 2]


def write_scene(path, ground_under_ball, centre_height):
    ball_y = ground_under_ball + 1.1
    lines = [
        "{",
        '  "camera": {"eye": [0, %.3f, 9.5], "look_at": [0, %.3f, 0], "up": [0, 1, 0], "fov_y": 45, "width": 640, "height": 480},'
        % (ball_y + 3.5, centre_height + 0.3),
        '  "materials": {',
        '    "ground": {"type": "diffuse", "albedo": [0.6, 0.55, 0.45]},',
        '    "glass": {"type": "dielectric", "ior": 1.5}',
        "  },",
        '  "shapes": [',
        '    {"type": "mesh", "file": "terrain.obj", "material": "ground"},',
        '    {"type": "sphere", "center": [0, %.3f, 0], "radius": 1, "material": "glass"}' % ball_y,
        "  ],",
        '  "lights": [',
        '    {"type": "point", "position": [3, %.3f, 2], "intensity": [400, 400, 400]}' % (ball_y + 6),
        "  ]",
        "}",
    ]
    with open(path, "w") as out:
        out.write("\n".join(lines) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    parser.add_argument("--grid", type=int, default=708, help="vertices per side (default 708: 999,698 triangles)")
    args = parser.parse_args()
    if args.grid < 2:
        parser.error("--grid must be at least 2")
    os.makedirs(args.directory, exist_ok=True)
    ground_under_ball, centre_height = write_mesh(os.path.join(args.directory, "terrain.obj"), args.grid)
    write_scene(os.path.join(args.directory, "terrain.json"), ground_under_ball, centre_height)
    print("wrote %s/terrain.obj (%d triangles) and terrain.json" % (args.directory, 2 * (args.grid - 1) ** 2))


if __name__ == "__main__":
    main()
