"""Builds a .vdb from the raw grids a firehair test wrote (the same voxels
the Rust side renders from memory), with Debian's pyopenvdb.

usage: /usr/bin/python3 make_vdb.py grids.json out.vdb

grids.json: {"voxel_size": s, "lo": [i, j, k], "size": [nx, ny, nz],
             "grids": {"density": "density.f32", ...}}
each .f32 file: nx*ny*nz little-endian float32, x slowest, z fastest
(array[x, y, z] is voxel lo + (x, y, z)).
"""
import json
import os
import sys

import numpy as np
import pyopenvdb as vdb


def main():
    spec_path, out = sys.argv[1], sys.argv[2]
    with open(spec_path) as f:
        spec = json.load(f)
    base = os.path.dirname(spec_path)
    size = tuple(spec["size"])
    grids = []
    for name, file in spec["grids"].items():
        data = np.fromfile(os.path.join(base, file), dtype="<f4").reshape(size)
        g = vdb.FloatGrid()
        g.copyFromArray(data, ijk=tuple(spec["lo"]), tolerance=0.0)
        g.transform = vdb.createLinearTransform(voxelSize=spec["voxel_size"])
        g.name = name
        g.gridClass = vdb.GridClass.FOG_VOLUME
        grids.append(g)
    vdb.write(out, grids=grids)


if __name__ == "__main__":
    main()
