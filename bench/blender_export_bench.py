"""The Blender exporter on a long shot, against Blender's own evaluation of the same frames.

  blender -b --python bench/blender_export_bench.py -- OUT_DIR [FRAMES] [ROUNDS]

Builds a 240-frame shot (default): a static set of 40 objects (about 120,000 triangles), one
character-like mesh (a smooth body of 20,000 triangles bent by a four-bone armature that moves
every frame) and a camera on a path. Then, ROUNDS times (default 3), alternately:
  * Blender alone: a render of a render engine that evaluates its depsgraph at every frame
    (RenderEngine.frame_set, what Cycles does) and reads nothing;
  * the export: blender/umbra_blender's export_scene over the same frames into OUT_DIR.
Prints each round's times, the median ratio export / evaluation, and what the export wrote
(files, bytes, which meshes got one file and which one per frame).
"""
import os
import statistics
import sys
import time

import bpy

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blender"))
from umbra_blender import export  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
out = os.path.abspath(args[0])
frames = int(args[1]) if len(args) > 1 else 240
rounds = int(args[2]) if len(args) > 2 else 3

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.frame_start, scene.frame_end = 1, frames
scene.render.resolution_x, scene.render.resolution_y = 320, 180

# The static set: 40 objects, each a subdivided primitive (2,000 to 4,000 triangles).
for i in range(40):
    x, y = (i % 8) * 2.5 - 9, (i // 8) * 2.5 - 5
    if i % 3 == 0:
        bpy.ops.mesh.primitive_monkey_add(size=0.8, location=(x, y, 0.8))
        bpy.ops.object.modifier_add(type="SUBSURF")
        bpy.context.active_object.modifiers[-1].levels = 1
        bpy.context.active_object.modifiers[-1].render_levels = 1
    elif i % 3 == 1:
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.6, location=(x, y, 0.6), segments=48,
                                             ring_count=24)
    else:
        bpy.ops.mesh.primitive_cylinder_add(radius=0.4, depth=1.5, location=(x, y, 0.75),
                                            vertices=64)
        bpy.ops.object.modifier_add(type="SUBSURF")
        bpy.context.active_object.modifiers[-1].levels = 2
        bpy.context.active_object.modifiers[-1].render_levels = 2
    bpy.context.active_object.name = "set%02d" % i
bpy.ops.mesh.primitive_plane_add(size=40)
bpy.context.active_object.name = "ground"

# The character: a tall subdivided cylinder with four bones, each bending every frame.
bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, location=(0, 0, 1.0), segments=128,
                                     ring_count=80)
body = bpy.context.active_object
body.name = "character"
body.scale = (0.35, 0.35, 1.0)
bpy.ops.object.transform_apply(scale=True)
bpy.ops.object.shade_smooth()
arm = bpy.data.armatures.new("rig")
rig = bpy.data.objects.new("rig", arm)
scene.collection.objects.link(rig)
bpy.context.view_layer.objects.active = rig
bpy.ops.object.mode_set(mode="EDIT")
bones = []
for b in range(4):
    e = arm.edit_bones.new("b%d" % b)
    e.head, e.tail = (0, 0, 0.5 * b), (0, 0, 0.5 * (b + 1))
    if bones:
        e.parent = bones[-1]
    bones.append(e)
bpy.ops.object.mode_set(mode="OBJECT")
groups = [body.vertex_groups.new(name="b%d" % b) for b in range(4)]
for v in body.data.vertices:
    z = v.co.z + 1.0
    for b, g in enumerate(groups):
        w = max(0.0, 1.0 - abs(z - (0.5 * b + 0.25)) / 0.5)
        if w > 0:
            g.add([v.index], w, "REPLACE")
body.modifiers.new("rig", "ARMATURE").object = rig
for b in range(4):
    pb = rig.pose.bones["b%d" % b]
    pb.rotation_mode = "XYZ"
    for f in range(1, frames + 1, 10):
        pb.rotation_euler = (0.3 * ((f // 10 + b) % 3 - 1), 0.2 * ((f // 10) % 2), 0)
        pb.keyframe_insert("rotation_euler", frame=f)

# A camera moving along a circle path.
bpy.ops.curve.primitive_bezier_circle_add(radius=12, location=(0, 0, 4))
path = bpy.context.active_object
path.data.path_duration = frames
cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
scene.collection.objects.link(cam)
scene.camera = cam
follow = cam.constraints.new("FOLLOW_PATH")
follow.target = path
follow.use_curve_follow = False
path.data.use_path = True
aim = cam.constraints.new("TRACK_TO")
aim.target = body
aim.track_axis = "TRACK_NEGATIVE_Z"
aim.up_axis = "UP_Y"
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
scene.collection.objects.link(sun)
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "bench_shot.blend"))
dg = bpy.context.evaluated_depsgraph_get()
tris = 0
for o in scene.objects:
    if o.type == "MESH":
        me = o.evaluated_get(dg).to_mesh()
        me.calc_loop_triangles()
        tris += len(me.loop_triangles)
        o.evaluated_get(dg).to_mesh_clear()
print("blender_export_bench: %d frames, %d objects, %d triangles" % (frames, len(scene.objects), tris))


class Evaluate(bpy.types.RenderEngine):
    """Blender alone: the render depsgraph at every frame, nothing read."""
    bl_idname = "UMBRA_BENCH_EVALUATE"
    bl_label = "evaluate"
    seconds = 0.0

    def render(self, depsgraph):
        start = time.perf_counter()
        for f in range(1, frames + 1):
            self.frame_set(f, subframe=0.0)
        type(self).seconds = time.perf_counter() - start


bpy.utils.register_class(Evaluate)


def evaluate():
    """Blender's own time for the shot: building the render depsgraph (the render operator, as
    the export pays it too) and evaluating every frame; and the frames alone."""
    engine = scene.render.engine
    scene.render.engine = Evaluate.bl_idname
    scene.render.use_compositing = False
    start = time.perf_counter()
    try:
        bpy.ops.render.render()
    finally:
        scene.render.engine = engine
    return time.perf_counter() - start, Evaluate.seconds


def export_once():
    start = time.perf_counter()
    warnings = export.export_scene(os.path.join(out, "umbra", "scene.json"), (1, frames), scene)
    return time.perf_counter() - start, warnings


ev, ex = [], []
for r in range(rounds):
    whole, frames_only = evaluate()
    ev.append(whole)
    t, warnings = export_once()
    ex.append(t)
    print("round %d: Blender's evaluation %.2f s (%.2f s of it the frames), the export %.2f s "
          "(%.2fx)" % (r + 1, ev[-1], frames_only, ex[-1], ex[-1] / ev[-1]))
ratios = sorted(e / v for e, v in zip(ex, ev))
assets = os.path.join(out, "umbra", "assets")
files = sorted(os.listdir(assets))
inodes = {}
for f in files:
    st = os.stat(os.path.join(assets, f))
    inodes[st.st_ino] = st.st_size
per_frame = sorted({f.split(".")[0] for f in files if f.count(".") >= 2})
print("blender_export_bench: evaluation median %.2f s, export median %.2f s, ratio median %.2fx "
      "(min %.2f, max %.2f)" % (statistics.median(ev), statistics.median(ex),
                                statistics.median(ratios), ratios[0], ratios[-1]))
print("blender_export_bench: %d names in assets/, %d distinct files, %.1f MB written; per-frame "
      "meshes: %s; one file each: %d" % (len(files), len(inodes), sum(inodes.values()) / 1e6,
                                         ", ".join(per_frame),
                                         sum(1 for f in files if f.count(".") == 1)))
if warnings:
    print("blender_export_bench: warnings: %s" % "; ".join(warnings))
