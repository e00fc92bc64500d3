"""Pixar's reference skinning: the world-space points of a mesh prim at given time codes, as
usd-core computes them, written as JSON for the Rust tests to compare against.

    bake_skinning.py STAGE MESH_PRIM --frames F1,F2,... OUT.json
    bake_skinning.py STAGE MESH_PRIM --first A --last B OUT.json

A skinned mesh (bound to a Skeleton under a SkelRoot) is baked with UsdSkel.BakeSkinning into the
stage's session layer (the files on disk are not touched), and read back; a time code that is not
one of the animation's samples (a fractional frame) is skinned with UsdSkel's skeleton and
skinning queries instead, the computation BakeSkinning runs. A mesh that is not skinned is read as
it is (its points at each time, time-sampled or not). Either way the points at each time are
transformed by the prim's ComputeLocalToWorldTransform(time). The output is in the stage's own
units and axes, no conversion:

    {"stage": STAGE, "prim": MESH_PRIM, "metersPerUnit": m, "upAxis": "Z"|"Y", "skinned": bool,
     "frames": {"1": [[x, y, z], ...], ...}}

Frame keys are the time codes as written ("1", "24", "10.5"). Prints one line per frame: the mean
displacement, from the first requested frame, of the vertices in the top 7% of the height (along
the up axis) at that first frame - for a character, the head."""

import argparse
import json
import sys

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel


def parse_times(args):
    if args.frames:
        times = [float(t) for t in args.frames.split(",") if t.strip()]
    elif args.first is not None and args.last is not None:
        times = [float(t) for t in range(args.first, args.last + 1)]
    else:
        sys.exit("give --frames F1,F2,... or --first A --last B")
    if not times:
        sys.exit("no frames requested")
    return times


def key(t):
    return str(int(t)) if float(t).is_integer() else repr(float(t))


def open_stage(path):
    stage = Usd.Stage.Open(path)
    if not stage:
        sys.exit(f"cannot open {path}")
    stage.SetEditTarget(stage.GetSessionLayer())
    return stage


def skel_root_of(stage, prim_path):
    """The SkelRoot to bake if the prim is skinned there, else None."""
    prim = stage.GetPrimAtPath(prim_path)
    root = UsdSkel.Root.Find(prim)
    if not root:
        return None
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.PrimDefaultPredicate)
    query = cache.GetSkinningQuery(prim)
    if not query or not (query.HasJointInfluences() or query.HasBlendShapes()):
        return None
    return root


def world_points(stage, prim_path, t):
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath(prim_path))
    pts = mesh.GetPointsAttr().Get(t)
    if pts is None:
        sys.exit(f"{prim_path} has no points at time {t}")
    xf = np.array(mesh.ComputeLocalToWorldTransform(t))  # row vectors: p' = [p 1] M
    p = np.array(pts, dtype=np.float64)
    return p @ xf[:3, :3] + xf[3, :3]


def query_points(stage, root_path, prim_path, t):
    """World-space skinned points at t from UsdSkel's skeleton and skinning queries."""
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath(root_path)), Usd.PrimDefaultPredicate)
    prim = stage.GetPrimAtPath(prim_path)
    skinning = cache.GetSkinningQuery(prim)
    if skinning.HasBlendShapes():
        sys.exit(f"{prim_path} has blend shapes: time {t} is off the baked samples")
    skel = cache.GetSkelQuery(UsdSkel.BindingAPI(prim).GetInheritedSkeleton())
    pts = UsdGeom.Mesh(prim).GetPointsAttr().Get(t)
    if not skinning.ComputeSkinnedPoints(skel.ComputeSkinningTransforms(t), pts, t):
        sys.exit(f"skinning {prim_path} failed at {t}")
    # Skinned points are in skeleton space.
    xf = np.array(skel.GetSkeleton().ComputeLocalToWorldTransform(t))
    p = np.array(pts, dtype=np.float64)
    return p @ xf[:3, :3] + xf[3, :3]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("stage")
    ap.add_argument("prim")
    ap.add_argument("out")
    ap.add_argument("--frames", help="comma-separated time codes")
    ap.add_argument("--first", type=int)
    ap.add_argument("--last", type=int)
    args = ap.parse_args()
    times = parse_times(args)

    stage = open_stage(args.stage)
    prim = stage.GetPrimAtPath(args.prim)
    if not prim or not prim.IsA(UsdGeom.Mesh):
        sys.exit(f"{args.prim} is not a Mesh on {args.stage}")
    root = skel_root_of(stage, args.prim)

    frames = {}
    skinned = root is not None
    off_sample = []
    if skinned:
        # One bake over the requested span. BakeSkinning samples at every time the skeleton, its
        # animation or the transforms are sampled in the interval; a requested time that is not one
        # of those (a fractional frame) would read interpolated baked points, so it is skinned
        # directly with UsdSkel's queries instead (the same skinning BakeSkinning runs).
        root_path = root.GetPath()
        query_stage = open_stage(args.stage)  # unbaked, for the queries
        if not UsdSkel.BakeSkinning(root, Gf.Interval(min(times), max(times))):
            sys.exit("UsdSkel.BakeSkinning failed")
        baked = set(UsdGeom.Mesh(stage.GetPrimAtPath(args.prim)).GetPointsAttr().GetTimeSamples())
        for t in times:
            if t in baked:
                frames[key(t)] = world_points(stage, args.prim, t)
            else:
                off_sample.append(t)
                frames[key(t)] = query_points(query_stage, root_path, args.prim, t)
        # The two paths agree (checked at the first baked time).
        if baked:
            t = min(baked)
            diff = np.abs(query_points(query_stage, root_path, args.prim, t) - world_points(stage, args.prim, t)).max()
            if diff > 1e-3 * max(1.0, np.abs(world_points(stage, args.prim, t)).max()):
                sys.exit(f"BakeSkinning and the skinning query differ by {diff} at {t}")
    else:
        for t in times:
            frames[key(t)] = world_points(stage, args.prim, t)

    up = UsdGeom.GetStageUpAxis(stage)
    out = {
        "stage": args.stage,
        "prim": args.prim,
        "metersPerUnit": UsdGeom.GetStageMetersPerUnit(stage),
        "upAxis": up,
        "skinned": skinned,
        "frames": {k: v.tolist() for k, v in frames.items()},
    }
    with open(args.out, "w") as f:
        json.dump(out, f)

    axis = 2 if up == "Z" else 1
    first = frames[key(times[0])]
    h = first[:, axis]
    top = h >= h.max() - 0.07 * (h.max() - h.min())
    n = len(first)
    for t in times:
        p = frames[key(t)]
        d = (p[top] - first[top]).mean(0)
        moved = np.abs(p - first).max()
        print(
            f"frame {key(t)}: {n} points, top {top.sum()} vertices moved "
            f"({d[0]:.3f}, {d[1]:.3f}, {d[2]:.3f}) = {np.linalg.norm(d):.3f} units from frame {key(times[0])} "
            f"(any point up to {moved:.3f})"
        )
    how = "not skinned"
    if skinned:
        how = "skinned with UsdSkel.BakeSkinning"
        if off_sample:
            how += f" ({', '.join(key(t) for t in off_sample)} off the animation's samples: UsdSkel skinning queries)"
    print(f"wrote {args.out}: {len(frames)} frames, {how}")


if __name__ == "__main__":
    main()
