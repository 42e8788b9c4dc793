"""Reads kanagawa's mesh files with independent readers and prints what it
found as JSON: meshio for PLY and OBJ, pxr (usd-core) for the USD stage.
A reader that is not installed is reported in "missing", not an error.

usage: read_meshes.py FILE.ply FILE.obj FILE.usda
"""
import json
import sys

out = {"missing": []}
ply, obj, usda = sys.argv[1:4]

try:
    import meshio
except ImportError:
    meshio = None
    out["missing"].append("meshio")

if meshio is not None:
    for key, path in (("ply", ply), ("obj", obj)):
        m = meshio.read(path)
        tris = sum(len(c.data) for c in m.cells if c.type == "triangle")
        entry = {"points": int(len(m.points)), "triangles": int(tris)}
        if key == "ply":
            entry["point_data"] = sorted(m.point_data.keys())
            if "crest" in m.point_data:
                entry["crest_max"] = float(m.point_data["crest"].max()) if len(m.points) else 0.0
        out[key] = entry

try:
    from pxr import Usd, UsdGeom
except ImportError:
    Usd = None
    out["missing"].append("pxr")

if Usd is not None:
    stage = Usd.Stage.Open(usda)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/kanagawa/water"))
    times = mesh.GetPointsAttr().GetTimeSamples()
    frames = []
    for t in times:
        points = mesh.GetPointsAttr().Get(t)
        counts = mesh.GetFaceVertexCountsAttr().Get(t)
        indices = mesh.GetFaceVertexIndicesAttr().Get(t)
        normals = mesh.GetNormalsAttr().Get(t)
        crest = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("crest")
        frames.append({
            "time": t,
            "points": len(points),
            "triangles": len(counts),
            "indices": len(indices),
            "normals": len(normals),
            "max_index": max(indices) if len(indices) else -1,
            "crest": len(crest.Get(t)),
            "crest_interpolation": crest.GetInterpolation(),
        })
    out["usd"] = {
        "start": stage.GetStartTimeCode(),
        "end": stage.GetEndTimeCode(),
        "fps": stage.GetTimeCodesPerSecond(),
        "up": UsdGeom.GetStageUpAxis(stage),
        "meters": UsdGeom.GetStageMetersPerUnit(stage),
        "normals_interpolation": mesh.GetNormalsInterpolation(),
        "foam": stage.GetPrimAtPath("/kanagawa/foam").GetTypeName(),
        "frames": frames,
    }

print(json.dumps(out))
