"""Blender 3.4 Mantaflow side of the firehair benchmark.

Runs inside `blender -b --factory-startup --python-exit-code 1 -P mantaflow_fire.py -- ARGS`.
Builds the same shot firehair simulates: the strands of the hair OBJ that firehair wrote
(two-vertex `l` segments) become tubes of the given radius, each tube a Mantaflow fire emitter;
a gas domain with an adaptive region covers them at the same voxel size. With `--animated` the
tubes move as firehair's strands did: frame f's OBJ (the frame-1 path with `.0001.` replaced by
the frame) becomes a shape key, blended linearly between frames, so Mantaflow emits from the
moving strands at every step. Steps the simulation frame by frame (REPLAY cache) and prints one
JSON line per frame with its wall time, then a summary line with peak resident memory and cache
bytes.

Example:
    blender -b --factory-startup -P mantaflow_fire.py -- --strands out/firehair_hair.0001.obj \
        --animated --voxel-size 0.0159 --frames 12 --cache /tmp/manta
"""

import argparse
import json
import os
import resource
import sys
import time

import bpy


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--strands", required=True, help="frame 1's hair OBJ written by firehair")
    p.add_argument("--animated", action="store_true",
                   help="move the tubes with every frame's hair OBJ (default: frame 1's, held still)")
    p.add_argument("--voxel-size", type=float, required=True, help="metres")
    p.add_argument("--frames", type=int, default=12)
    p.add_argument("--tube-radius", type=float, default=0.006, help="emitter tube radius, metres")
    p.add_argument("--padding", type=float, default=0.25, help="domain padding around the strands, metres")
    p.add_argument("--cache", required=True, help="cache folder (emptied first)")
    return p.parse_args(argv)


def clear_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def read_strands(path):
    """OBJ line segments -> (vertices, edges)."""
    verts, edges = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append(tuple(float(x) for x in parts[1:4]))
            elif parts[0] == "l":
                idx = [int(x.split("/")[0]) - 1 for x in parts[1:]]
                edges.extend(zip(idx, idx[1:]))
    return verts, edges


def import_strands(path, radius, name="strands"):
    """OBJ line segments -> one tube mesh (curve with a bevel, converted to mesh)."""
    verts, edges = read_strands(path)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, edges, [])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.convert(target="CURVE")
    obj.data.bevel_depth = radius
    obj.data.bevel_resolution = 1
    bpy.ops.object.convert(target="MESH")
    obj.select_set(False)
    return obj, verts


def animate_strands(obj, first_path, frames, radius):
    """One shape key per frame f >= 2 (that frame's strands as tubes), weight 1 at f and 0 at
    f +- 1, linear in between: the tubes move as the strands did, between frames too."""
    obj.shape_key_add(name="frame1")
    all_verts = []
    for f in range(2, frames + 1):
        path = first_path.replace(".0001.", f".{f:04d}.")
        tmp, verts = import_strands(path, radius, name=f"tmp{f}")
        all_verts.extend(verts)
        if len(tmp.data.vertices) != len(obj.data.vertices):
            sys.exit(f"{path}: {len(tmp.data.vertices)} tube vertices, frame 1 has {len(obj.data.vertices)}")
        key = obj.shape_key_add(name=f"frame{f}", from_mix=False)
        for kv, mv in zip(key.data, tmp.data.vertices):
            kv.co = mv.co
        bpy.data.objects.remove(tmp, do_unlink=True)
        for at, value in ((f - 1, 0.0), (f, 1.0), (f + 1, 0.0)):
            key.value = value
            key.keyframe_insert("value", frame=at)
    for fc in obj.data.shape_keys.animation_data.action.fcurves:
        for kp in fc.keyframe_points:
            kp.interpolation = "LINEAR"
    bpy.context.view_layer.objects.active = obj
    return all_verts


def make_domain(verts, padding, voxel_size, cache):
    lo = [min(v[i] for v in verts) - padding for i in range(3)]
    hi = [max(v[i] for v in verts) + padding for i in range(3)]
    hi[2] += 2 * padding  # room for the rising fire
    size = [h - l for l, h in zip(lo, hi)]
    centre = [(l + h) / 2 for l, h in zip(lo, hi)]
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=centre)
    dom = bpy.context.active_object
    dom.scale = size
    bpy.ops.object.modifier_add(type="FLUID")
    settings = dom.modifiers["Fluid"]
    settings.fluid_type = "DOMAIN"
    d = settings.domain_settings
    d.domain_type = "GAS"
    d.resolution_max = max(8, int(round(max(size) / voxel_size)))
    d.use_adaptive_domain = True
    d.cache_directory = cache
    d.cache_type = "REPLAY"
    d.cache_frame_start = 1
    d.cache_frame_end = 100000
    d.use_noise = False
    return dom, max(size) / d.resolution_max


def make_emitter(obj):
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.modifier_add(type="FLUID")
    m = obj.modifiers["Fluid"]
    m.fluid_type = "FLOW"
    f = m.flow_settings
    f.flow_type = "FIRE"
    f.flow_behavior = "INFLOW"
    f.flow_source = "MESH"
    f.surface_distance = 0.5


def dir_bytes(path):
    total = 0
    for root, _, files in os.walk(path):
        for name in files:
            total += os.path.getsize(os.path.join(root, name))
    return total


def main():
    args = parse_args()
    os.makedirs(args.cache, exist_ok=True)
    clear_scene()
    obj, verts = import_strands(args.strands, args.tube_radius)
    if args.animated:
        # The domain covers where the strands go over the shot.
        verts = verts + animate_strands(obj, args.strands, args.frames, args.tube_radius)
    dom, voxel = make_domain(verts, args.padding, args.voxel_size, args.cache)
    make_emitter(obj)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, args.frames
    scene.frame_set(1)
    for frame in range(2, args.frames + 1):
        t0 = time.perf_counter()
        scene.frame_set(frame)
        dt = time.perf_counter() - t0
        print(json.dumps({"peer": "mantaflow", "frame": frame, "seconds": dt}), flush=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({
        "peer": "mantaflow",
        "summary": True,
        "voxel_size": voxel,
        "resolution_max": dom.modifiers["Fluid"].domain_settings.resolution_max,
        "animated": args.animated,
        "peak_rss_bytes": peak,
        "cache_bytes": dir_bytes(args.cache),
    }), flush=True)


main()
