"""Reads a stage written by `kanagawa mesh --format usd` with Blender's own
USD importer and prints what Blender made of it: per object its modifiers
and attributes, and per frame the evaluated mesh's vertex and face counts.
Fails (exit 1) unless the water mesh comes with a Mesh Sequence Cache
modifier, carries the crest/wall/air attributes and changes from frame to
frame.

    python check_usd_in_blender.py STAGE.usda     (Python with `bpy`:
                                                   pip install bpy==4.2.0)
    blender -b -P check_usd_in_blender.py -- STAGE.usda
"""

import sys

import bpy

stage = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else sys.argv[1]
bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.wm.usd_import(filepath=stage)
scene = bpy.context.scene
print(f"import {result}; frames {scene.frame_start}..{scene.frame_end}")
ok = "FINISHED" in result
water = None
for obj in (o for o in bpy.data.objects if o.type == "MESH"):
    modifiers = [m.type for m in obj.modifiers]
    attributes = sorted(a.name for a in obj.data.attributes if not a.name.startswith("."))
    counts = []
    for frame in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(frame)
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        mesh = evaluated.to_mesh()
        counts.append((frame, len(mesh.vertices), len(mesh.polygons)))
        evaluated.to_mesh_clear()
    print(f"{obj.name}: modifiers {modifiers}, attributes {attributes}")
    print(f"  (frame, vertices, faces): {counts}")
    if obj.name == "water":
        water = (modifiers, attributes, counts)
if water is None:
    print("no water mesh")
    ok = False
else:
    modifiers, attributes, counts = water
    ok &= "MESH_SEQUENCE_CACHE" in modifiers
    ok &= all(a in attributes for a in ("crest", "wall", "air"))
    ok &= len({c[1] for c in counts}) > 1 or len(counts) == 1
print("PASS" if ok else "FAIL")
sys.exit(0 if ok else 1)
