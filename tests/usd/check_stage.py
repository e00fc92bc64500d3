"""Reads a firehair USD stage back with Pixar's usd-core and checks it
against the cache it describes. Prints one line per failed check and exits
1 if any failed, else prints a summary and exits 0.

    check_stage.py STAGE.usda --first F --last L --fps FPS --fov DEG [--head-mesh OBJ] [--body PRIM]

Checks: stage metadata (Y up, 1 m per unit, frame rate, time codes = the
frame range); every OpenVDBAsset field resolves, at every frame, to an
existing .vdb that holds a grid of that name (read with pyopenvdb); the
curves equal the OBJ strands and their sidecar velocities exactly (float32);
the character and camera are there (with --head-mesh, the head is an Xform
holding a Mesh whose points are the OBJ's vertices and whose faces are its
fan-triangulated polygons, and no Sphere; with --body, the studio's body composes at PRIM as a
Mesh with points and the mannequin is absent); Pixar's validators (UsdValidation, the
checks usdchecker runs) report nothing."""

import argparse
import json
import math
import os
import sys

import numpy as np
import pyopenvdb
from pxr import Sdf, Usd, UsdGeom, UsdValidation, UsdVol

ap = argparse.ArgumentParser()
ap.add_argument("stage")
ap.add_argument("--first", type=int, required=True)
ap.add_argument("--last", type=int, required=True)
ap.add_argument("--fps", type=float, required=True)
ap.add_argument("--fov", type=float, required=True)
ap.add_argument("--head-mesh", help="the scene's groom.mesh OBJ, when the head is a mesh")
ap.add_argument("--body", help="the composed path of the [shot] body's mesh, when the character is a studio's body")
args = ap.parse_args()

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


stage = Usd.Stage.Open(args.stage)
check(UsdGeom.GetStageUpAxis(stage) == "Y", "up axis is not Y")
check(UsdGeom.GetStageMetersPerUnit(stage) == 1.0, "metersPerUnit is not 1")
check(stage.GetFramesPerSecond() == args.fps, f"framesPerSecond {stage.GetFramesPerSecond()} != {args.fps}")
check(stage.GetTimeCodesPerSecond() == args.fps, "timeCodesPerSecond differs from the scene's fps")
check(stage.GetStartTimeCode() == args.first, f"startTimeCode {stage.GetStartTimeCode()} != {args.first}")
check(stage.GetEndTimeCode() == args.last, f"endTimeCode {stage.GetEndTimeCode()} != {args.last}")
check(stage.GetDefaultPrim().GetPath() == Sdf.Path("/Shot"), "the default prim is not /Shot")
frames = list(range(args.first, args.last + 1))

# The fire.
volume = UsdVol.Volume(stage.GetPrimAtPath("/Shot/Fire"))
check(bool(volume), "no Volume at /Shot/Fire")
fields = volume.GetFieldPaths() if volume else {}
check(len(fields) > 0, "the volume has no fields")
grids_of = {}
checked_files = 0
for name, path in sorted(fields.items()):
    asset = UsdVol.OpenVDBAsset(stage.GetPrimAtPath(path))
    check(bool(asset), f"field {name} is not an OpenVDBAsset")
    grid = asset.GetFieldNameAttr().Get()
    check(grid == name, f"field {name} has fieldName {grid}")
    if name == "vel":
        check(asset.GetVectorDataRoleHintAttr().Get() == "Vector", "vel has no Vector role hint")
        check(asset.GetFieldDataTypeAttr().Get() == "float3", "vel is not float3")
    samples = asset.GetFilePathAttr().GetTimeSamples()
    check(samples == [float(f) for f in frames], f"field {name}: file samples {samples[:3]}… do not cover {args.first}-{args.last}")
    for f in frames:
        p = asset.GetFilePathAttr().Get(f)
        resolved = p.resolvedPath if p else ""
        if not resolved or not os.path.isfile(resolved):
            check(False, f"field {name} frame {f}: {p} does not resolve to a file")
            continue
        if resolved not in grids_of:
            grids_of[resolved] = {m.name for m in pyopenvdb.readAllGridMetadata(resolved)}
            checked_files += 1
        check(grid in grids_of[resolved], f"{resolved} holds no grid {grid}")

# The strands: points and velocities equal the OBJ and its sidecar.
curves = UsdGeom.BasisCurves(stage.GetPrimAtPath("/Shot/Hair"))
check(bool(curves), "no BasisCurves at /Shot/Hair")
check(curves.GetTypeAttr().Get() == "linear", "curves are not linear")
counts = list(curves.GetCurveVertexCountsAttr().Get())
widths = np.array(curves.GetWidthsAttr().Get(), dtype=np.float32)
check(curves.GetWidthsInterpolation() == UsdGeom.Tokens.vertex, "widths are not per vertex")
check(len(widths) == sum(counts) and (widths > 0).all(), "widths do not give each vertex a positive width")
check(curves.GetPointsAttr().GetTimeSamples() == [float(f) for f in frames], "point samples do not cover the frame range")
stage_dir = os.path.dirname(os.path.abspath(args.stage))
name = os.path.basename(args.stage)[: -len(".usda")]
worst = 0.0
for f in frames:
    obj = os.path.join(stage_dir, f"{name}_hair.{f:04d}.obj")
    verts = np.array(
        [[float(x) for x in line.split()[1:4]] for line in open(obj) if line.startswith("v ")],
        dtype=np.float32,
    )
    pts = np.array(curves.GetPointsAttr().Get(f), dtype=np.float32)
    if pts.shape != verts.shape:
        check(False, f"frame {f}: {pts.shape} points on the stage, {verts.shape} in {obj}")
        continue
    worst = max(worst, float(np.abs(pts - verts).max()))
    side = json.load(open(obj[:-4] + ".json"))
    vel = np.array([v for s in side["strands"] for v in s["velocities"]], dtype=np.float32)
    check(np.array_equal(np.array(curves.GetVelocitiesAttr().Get(f), dtype=np.float32), vel), f"frame {f}: velocities differ from the sidecar")
    lo, hi = (np.array(e) for e in curves.GetExtentAttr().Get(f))
    check((pts >= lo - 1e-6).all() and (pts <= hi + 1e-6).all(), f"frame {f}: points outside the extent")
check(worst == 0.0, f"curve points differ from the OBJ strands by up to {worst}")

# The character and the camera.
head_schema = UsdGeom.Xform if args.head_mesh else UsdGeom.Sphere
parts = [("Head", head_schema), ("Neck", UsdGeom.Capsule), ("Torso", UsdGeom.Capsule)]
if args.body:
    # The studio's body: referenced, composed into a Mesh with points, and no mannequin.
    parts = []
    body = UsdGeom.Mesh(stage.GetPrimAtPath(args.body))
    check(bool(body), f"no Mesh at {args.body}")
    if body:
        check(len(body.GetPointsAttr().Get(args.first) or []) > 0, f"{args.body} has no points")
        check(bool(body.GetPrim().GetPrimStack()), f"{args.body} comes from no layer")
    for part in ["Head", "Neck", "Torso"]:
        check(not stage.GetPrimAtPath(f"/Shot/Character/{part}"), f"a body shot has the mannequin's {part}")
for part, schema in parts:
    prim = stage.GetPrimAtPath(f"/Shot/Character/{part}")
    check(bool(schema(prim)), f"no {schema.__name__} at /Shot/Character/{part}")
    if prim:
        xf = UsdGeom.Xformable(prim).GetOrderedXformOps()
        check(len(xf) == 1 and len(xf[0].GetTimeSamples()) == len(frames), f"{part}: transform not sampled per frame")
head = stage.GetPrimAtPath("/Shot/Character/Head")
if args.body:
    pass
elif args.head_mesh:
    check(not UsdGeom.Sphere(head), "the head is a Sphere, not the mesh")
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Shot/Character/Head/Mesh"))
    check(bool(mesh), "no Mesh at /Shot/Character/Head/Mesh")
    verts, faces = [], []
    for line in open(args.head_mesh):
        f = line.split("#")[0].split()
        if f and f[0] == "v":
            verts.append([float(x) for x in f[1:4]])
        elif f and f[0] == "f":
            idx = [int(x.split("/")[0]) for x in f[1:]]
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
            faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    verts = np.array(verts, dtype=np.float32)
    if mesh:
        pts = np.array(mesh.GetPointsAttr().Get(), dtype=np.float32)
        check(pts.shape == verts.shape and np.array_equal(pts, verts), f"the head mesh's points differ from the vertices of {args.head_mesh}")
        check(not mesh.GetPointsAttr().GetTimeSamples(), "the head mesh's points are time-sampled (the Xform moves them)")
        check(list(mesh.GetFaceVertexCountsAttr().Get()) == [3] * len(faces), "faceVertexCounts differ from the OBJ's triangles")
        check(list(mesh.GetFaceVertexIndicesAttr().Get()) == [i for t in faces for i in t], "faceVertexIndices differ from the OBJ's faces")
        check(mesh.GetSubdivisionSchemeAttr().Get() == "none", "the head mesh is subdivided")
        lo, hi = (np.array(e) for e in mesh.GetExtentAttr().Get())
        check(np.array_equal(lo, verts.min(0)) and np.array_equal(hi, verts.max(0)), "the head mesh's extent is not its bounds")
else:
    check(not stage.GetPrimAtPath("/Shot/Character/Head/Mesh"), "a sphere head has a Mesh")
cam = UsdGeom.Camera(stage.GetPrimAtPath("/Shot/Camera"))
check(bool(cam), "no Camera at /Shot/Camera")
if cam:
    fov = 2 * math.degrees(math.atan(cam.GetVerticalApertureAttr().Get() / (2 * cam.GetFocalLengthAttr().Get())))
    check(abs(fov - args.fov) < 1e-3, f"camera field of view {fov} != {args.fov}")

# Pixar's validators.
validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
errors = UsdValidation.ValidationContext(validators).Validate(stage)
for e in errors:
    check(False, f"validator {e.GetName()}: {e.GetMessage()}")

for f in failures:
    print("FAIL", f)
print(f"checked {len(frames)} frames, {len(fields)} fields, {checked_files} files, {len(validators)} validators, {len(failures)} failures")
sys.exit(1 if failures else 0)
