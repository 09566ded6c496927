"""Builds the animated shot of tests/blender/test_blender_animation.cpp, saves it as
OUT_DIR/shot.blend and renders frames with Cycles to OUT_DIR/cycles.####.exr (linear, Standard
view, no denoising, diffuse materials so that the comparison sees placement, not BSDF models).

  blender -b --python tests/blender/animated_shot.py -- OUT_DIR [SAMPLES] [BLUR] [FRAMES]

BLUR: none (default), center or start: motion blur with a 0.5 shutter centred on the frame or
starting on it; cut: no blur, and timeline markers cut to a second camera on frame 7. FRAMES: A-B, the frames Cycles renders (default 1-12; 0 renders none).

Over frames 1-12: the camera dollies in and its focal length goes from 35 to 45 mm; the cube
"slider" (in "Umbra Casters") slides 4 m along +X and turns 90 degrees about Z, a sphere
"rider" is parented to it and a small bright emissive "marker" rides on top; the point light
"lamp" has keyed power, the spot "spot" a keyed cone and blend, the area light "panel" a keyed
size and power, the sun a keyed angle, the world a keyed strength and the floor a keyed colour; a cylinder "bender" is bent by a two-bone armature; "blinker" is hidden
from the render on frames 5-8; 50 particles of an icosphere stand on a pad.
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402
from scene_kit import diffuse, light  # noqa: E402

args = kit.script_args()
out = os.path.abspath(args[0])
samples = int(args[1]) if len(args) > 1 else 64
blur = args[2] if len(args) > 2 else "none"
frames = args[3] if len(args) > 3 else "1-12"
os.makedirs(out, exist_ok=True)
scene = kit.empty_cycles_scene(samples=samples, resolution=(128, 72), frames=(1, 12))
c = scene.cycles
scene.render.fps = 24
if blur in ("center", "start"):
    scene.render.use_motion_blur = True
    scene.render.motion_blur_shutter = 0.5
    c.motion_blur_position = "CENTER" if blur == "center" else "START"


def key(obj, path, frame, value, data=None):
    target = data or obj
    setattr(target, path, value)
    target.keyframe_insert(path, frame=frame)


def linear(idblock):
    if idblock.animation_data and idblock.animation_data.action:
        for fc in idblock.animation_data.action.fcurves:
            for kp in fc.keyframe_points:
                kp.interpolation = "LINEAR"


casters = bpy.data.collections.new("Umbra Casters")
scene.collection.children.link(casters)

bpy.ops.mesh.primitive_plane_add(size=14, location=(0, 0, 0))
floor = bpy.context.active_object
floor.name = "floor"
floor.data.materials.append(diffuse("floor", (0.6, 0.6, 0.6)))

bpy.ops.mesh.primitive_cube_add(size=0.8, location=(-2.0, 0.0, 0.4))
slider = bpy.context.active_object
slider.name = "slider"
slider.data.materials.append(diffuse("slider", (0.7, 0.25, 0.15)))
for coll in slider.users_collection:
    coll.objects.unlink(slider)
casters.objects.link(slider)
key(slider, "location", 1, (-2.0, 0.0, 0.4))
key(slider, "location", 12, (2.0, 0.0, 0.4))
key(slider, "rotation_euler", 1, (0, 0, 0))
key(slider, "rotation_euler", 12, (0, 0, math.radians(90)))
linear(slider)

bpy.ops.mesh.primitive_uv_sphere_add(radius=0.25, location=(0, 0.8, 0.25), segments=32,
                                     ring_count=16)
rider = bpy.context.active_object
rider.name = "rider"
bpy.ops.object.shade_smooth()
rider.data.materials.append(diffuse("rider", (0.2, 0.5, 0.7)))
rider.parent = slider
rider.matrix_parent_inverse = slider.matrix_world.inverted()

bpy.ops.mesh.primitive_cube_add(size=0.16, location=(-2.0, 0.0, 0.9))
marker = bpy.context.active_object
marker.name = "marker"
marker.data.materials.append(diffuse("marker", (1, 1, 1), emission=40.0))
marker.parent = slider
marker.matrix_parent_inverse = slider.matrix_world.inverted()

# A cylinder bent by an armature: the upper bone turns 60 degrees over the shot.
bpy.ops.mesh.primitive_cylinder_add(radius=0.2, depth=1.6, location=(1.5, 1.8, 0.8), vertices=24)
bender = bpy.context.active_object
bender.name = "bender"
bender.data.materials.append(diffuse("bender", (0.5, 0.6, 0.3)))
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.subdivide(number_cuts=10)
bpy.ops.object.mode_set(mode="OBJECT")
arm_data = bpy.data.armatures.new("rig")
rig = bpy.data.objects.new("rig", arm_data)
scene.collection.objects.link(rig)
rig.location = (1.5, 1.8, 0.0)
bpy.context.view_layer.objects.active = rig
bpy.ops.object.mode_set(mode="EDIT")
low = arm_data.edit_bones.new("low")
low.head, low.tail = (0, 0, 0), (0, 0, 0.8)
up = arm_data.edit_bones.new("up")
up.head, up.tail = (0, 0, 0.8), (0, 0, 1.6)
up.parent = low
bpy.ops.object.mode_set(mode="OBJECT")
g_low = bender.vertex_groups.new(name="low")
g_up = bender.vertex_groups.new(name="up")
for v in bender.data.vertices:
    z = v.co.z + 0.8  # 0 at the foot, 1.6 at the top
    w = min(1.0, max(0.0, (z - 0.6) / 0.4))
    g_low.add([v.index], 1.0 - w, "REPLACE")
    g_up.add([v.index], w, "REPLACE")
mod = bender.modifiers.new("rig", "ARMATURE")
mod.object = rig
pose = rig.pose.bones["up"]
pose.rotation_mode = "XYZ"
key(pose, "rotation_euler", 1, (0, 0, 0))
key(pose, "rotation_euler", 12, (math.radians(60), 0, 0))
linear(rig)

bpy.ops.mesh.primitive_cube_add(size=0.6, location=(-1.2, 2.2, 0.3))
blinker = bpy.context.active_object
blinker.name = "blinker"
blinker.data.materials.append(diffuse("blinker", (0.8, 0.8, 0.2)))
for f, hidden in ((1, False), (5, True), (9, False)):
    key(blinker, "hide_render", f, hidden)

# 50 particles of a small icosphere on a pad, emitted on frame 1 and standing still.
bpy.ops.mesh.primitive_ico_sphere_add(radius=0.07, subdivisions=1, location=(0, -30, 0))
pebble = bpy.context.active_object
pebble.name = "pebble"
pebble.data.materials.append(diffuse("pebble", (0.8, 0.8, 0.8)))
pebble.hide_render = True  # only its instances render
bpy.ops.mesh.primitive_plane_add(size=1.6, location=(-2.6, -1.9, 0.01))
pad = bpy.context.active_object
pad.name = "pad"
pad.data.materials.append(diffuse("pad", (0.3, 0.3, 0.35)))
ps_mod = pad.modifiers.new("pebbles", "PARTICLE_SYSTEM")
ps = ps_mod.particle_system.settings
ps.count = 50
ps.frame_start, ps.frame_end = 1, 1
ps.lifetime = 1000
ps.physics_type = "NO"
ps.emit_from = "FACE"
ps.render_type = "OBJECT"
ps.instance_object = pebble
ps.particle_size = 1.0
ps_mod.particle_system.seed = 3
pad.show_instancer_for_render = True


sun = light("SUN", "sun", (0, 0, 10), (math.radians(35), math.radians(15), math.radians(40)), 2.0)
key(sun, "angle", 1, math.radians(1), data=sun.data)
key(sun, "angle", 12, math.radians(8), data=sun.data)
linear(sun.data)
lamp = light("POINT", "lamp", (0.5, -1.5, 3.0), (0, 0, 0), 150, shadow_soft_size=0)
key(lamp, "energy", 1, 150.0, data=lamp.data)
key(lamp, "energy", 12, 900.0, data=lamp.data)
linear(lamp.data)
# A spot whose cone and blend open, and an area light that grows and dims, both moving.
spot = light("SPOT", "spot", (-3.0, 2.5, 3.5), (math.radians(40), 0, math.radians(-140)), 300,
             shadow_soft_size=0, spot_size=math.radians(30), spot_blend=0.1)
key(spot, "spot_size", 1, math.radians(30), data=spot.data)
key(spot, "spot_size", 12, math.radians(70), data=spot.data)
key(spot, "spot_blend", 1, 0.1, data=spot.data)
key(spot, "spot_blend", 12, 0.6, data=spot.data)
key(spot, "location", 1, (-3.0, 2.5, 3.5))
key(spot, "location", 12, (-1.0, 2.5, 3.5))
linear(spot)
linear(spot.data)
area = light("AREA", "panel", (2.5, 2.5, 2.5), (math.radians(-45), 0, math.radians(30)), 200,
             shape="RECTANGLE", size=0.5, size_y=0.3)
key(area, "size", 1, 0.5, data=area.data)
key(area, "size", 12, 1.5, data=area.data)
key(area, "energy", 1, 200.0, data=area.data)
key(area, "energy", 12, 80.0, data=area.data)
key(area, "location", 1, (2.5, 2.5, 2.5))
key(area, "location", 12, (3.5, 1.5, 2.5))
linear(area)
linear(area.data)

world = bpy.data.worlds.new("world")
world.use_nodes = True
bg = world.node_tree.nodes["Background"]
bg.inputs["Color"].default_value = (0.3, 0.35, 0.45, 1)
bg.inputs["Strength"].default_value = 0.5
bg.inputs["Strength"].keyframe_insert("default_value", frame=1)
bg.inputs["Strength"].default_value = 0.2
bg.inputs["Strength"].keyframe_insert("default_value", frame=12)
linear(world.node_tree)
scene.world = world
# The floor's colour is keyed too (an animated material input).
fc = floor.data.materials[0].node_tree.nodes["Diffuse BSDF"].inputs["Color"]
fc.keyframe_insert("default_value", frame=1)
fc.default_value = (0.7, 0.55, 0.4, 1)
fc.keyframe_insert("default_value", frame=12)
linear(floor.data.materials[0].node_tree)

cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
scene.collection.objects.link(cam)
scene.camera = cam
for f, loc in ((1, (7.5, -7.5, 5.0)), (12, (5.0, -6.0, 3.8))):
    key(cam, "location", f, loc)
track = cam.constraints.new("TRACK_TO")
target = bpy.data.objects.new("aim", None)
target.location = (0, 0.3, 0.4)
scene.collection.objects.link(target)
track.target = target
track.track_axis = "TRACK_NEGATIVE_Z"
track.up_axis = "UP_Y"
key(cam, "lens", 1, 35.0, data=cam.data)
key(cam, "lens", 12, 45.0, data=cam.data)
linear(cam)
linear(cam.data)

if blur == "cut":
    # A cut: timeline markers switch to a second camera, looking from the other side, on frame 7.
    cam2 = bpy.data.objects.new("camera2", bpy.data.cameras.new("camera2"))
    scene.collection.objects.link(cam2)
    cam2.location = (-6.0, 6.5, 4.0)
    cam2.data.lens = 28
    aim2 = cam2.constraints.new("TRACK_TO")
    aim2.target = target
    aim2.track_axis = "TRACK_NEGATIVE_Z"
    aim2.up_axis = "UP_Y"
    scene.timeline_markers.new("A", frame=1).camera = cam
    scene.timeline_markers.new("B", frame=7).camera = cam2

bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "shot.blend"))
if frames != "0":
    a, _, b = frames.partition("-")
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    for f in range(int(a), int(b or a) + 1):
        scene.frame_set(f)
        scene.render.filepath = os.path.join(out, "cycles.%04d.exr" % f)
        bpy.ops.render.render(write_still=True)
print("animated_shot: wrote", out)
