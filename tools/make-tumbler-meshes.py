#!/usr/bin/env python3
"""Writes the smooth meshes of scenes/tumbler.json: a thick-walled glass tumbler (a lathe of
its profile) and a ring (a torus), both with exact vertex normals, in metres.

    tools/make-tumbler-meshes.py scenes/tumbler

The meshes are committed; this script says how they were made and remakes them.
"""
import math
import os
import sys


def lathe(profile, segments):
    """Revolves (radius, height, normal radius, normal height) points about +y. Consecutive
    points form faces; a point repeated with another normal makes a crease."""
    vertices, normals, faces = [], [], []
    for r, y, nr, ny in profile:
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            c, s = math.cos(phi), math.sin(phi)
            vertices.append((r * c, y, r * s))
            length = math.hypot(nr, ny)
            normals.append((nr / length * c, ny / length, nr / length * s))
    for i in range(len(profile) - 1):
        if profile[i][:2] == profile[i + 1][:2]:
            continue  # a crease: the same point twice, no face between
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            c, d = (i + 1) * segments + (j + 1) % segments, (i + 1) * segments + j
            faces.append((a, d, c))
            faces.append((a, c, b))
    return vertices, normals, faces


def tumbler():
    outer, inner, height, base = 0.04, 0.036, 0.11, 0.012
    profile = []
    # Outer bottom (normal down), from the axis out to the foot's rounded edge.
    for k in range(6):
        profile.append((outer * k / 5 * 0.9, 0.0, 0.0, -1.0))
    for k in range(7):  # the rounded foot, quarter circle of radius 0.1 outer
        a = -math.pi / 2 + (math.pi / 2) * k / 6
        rc = 0.1 * outer
        profile.append((0.9 * outer + rc * math.cos(a), rc + rc * math.sin(a), math.cos(a), math.sin(a)))
    # Outer wall, then the rounded rim over to the inner wall.
    for k in range(1, 12):
        profile.append((outer, 0.1 * outer + (height - 0.1 * outer) * k / 11, 1.0, 0.0))
    thickness = outer - inner
    for k in range(1, 9):
        a = math.pi * k / 8
        profile.append((inner + thickness / 2 + thickness / 2 * math.cos(a), height + thickness / 2 * math.sin(a),
                        math.cos(a), math.sin(a)))
    # Inner wall (normal toward the axis: the glass is outside it), down to the inner floor.
    for k in range(1, 12):
        profile.append((inner, height - (height - base) * k / 11, -1.0, 0.0))
    profile.append((inner, base, 0.0, 1.0))  # crease into the inner floor
    for k in range(1, 6):
        profile.append((inner * (1 - k / 5), base, 0.0, 1.0))
    return lathe(profile, 96)


def torus(major, minor, rings, sides):
    vertices, normals, faces = [], [], []
    for i in range(rings):
        u = 2 * math.pi * i / rings
        for j in range(sides):
            v = 2 * math.pi * j / sides
            n = (math.cos(v) * math.cos(u), math.sin(v), math.cos(v) * math.sin(u))
            vertices.append(((major + minor * math.cos(v)) * math.cos(u), minor * math.sin(v),
                             (major + minor * math.cos(v)) * math.sin(u)))
            normals.append(n)
    for i in range(rings):
        for j in range(sides):
            a, b = i * sides + j, i * sides + (j + 1) % sides
            c, d = ((i + 1) % rings) * sides + (j + 1) % sides, ((i + 1) % rings) * sides + j
            faces.append((a, b, c))
            faces.append((a, c, d))
    return vertices, normals, faces


def write(path, mesh, comment):
    vertices, normals, faces = mesh
    with open(path, "w") as out:
        out.write("# " + comment + " (tools/make-tumbler-meshes.py)\n")
        for v in vertices:
            out.write("v %.6f %.6f %.6f\n" % v)
        for n in normals:
            out.write("vn %.6f %.6f %.6f\n" % n)
        for f in faces:
            out.write("f %d//%d %d//%d %d//%d\n" % (f[0] + 1, f[0] + 1, f[1] + 1, f[1] + 1, f[2] + 1, f[2] + 1))


def main():
    directory = sys.argv[1] if len(sys.argv) > 1 else "scenes/tumbler"
    os.makedirs(directory, exist_ok=True)
    write(os.path.join(directory, "tumbler.obj"), tumbler(), "a thick-walled glass tumbler, 8 cm wide, 11 cm tall")
    write(os.path.join(directory, "ring.obj"), torus(0.025, 0.004, 96, 24), "a ring, 5 cm across, 8 mm thick")


if __name__ == "__main__":
    main()
