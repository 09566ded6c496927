"""An animated shot with what Umbra's scene format cannot hold (tests/blender/
test_blender_animation.cpp): motion blur with a shaped shutter curve and a rolling shutter, a
mesh whose topology changes every frame and within the shutter (a Build modifier), and falling
particles (instances that move, which Umbra renders per frame without blur). Saves
OUT_DIR/warnings.blend.

  blender -b --python tests/blender/animation_warnings_scene.py -- OUT_DIR
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402

out = os.path.abspath(kit.script_args()[0])
os.makedirs(out, exist_ok=True)
scene = kit.empty_cycles_scene(samples=4, resolution=(32, 24), frames=(1, 6))
scene.render.use_motion_blur = True
scene.render.motion_blur_shutter = 0.5
scene.cycles.rolling_shutter_type = "TOP"
curve = scene.render.motion_blur_shutter_curve
curve.curves[0].points[1].location = (0.5, 0.3)
curve.update()

bpy.ops.mesh.primitive_plane_add(size=10)
bpy.context.active_object.name = "floor"

bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8, size=2, location=(0, 0, 1))
grower = bpy.context.active_object
grower.name = "grower"
build = grower.modifiers.new("build", "BUILD")
build.frame_start = 0
build.frame_duration = 6

bpy.ops.mesh.primitive_ico_sphere_add(radius=0.05, subdivisions=1, location=(0, -30, 0))
pebble = bpy.context.active_object
pebble.name = "pebble"
pebble.hide_render = True
bpy.ops.mesh.primitive_plane_add(size=1, location=(2, 0, 2))
pad = bpy.context.active_object
pad.name = "pad"
ps_mod = pad.modifiers.new("pebbles", "PARTICLE_SYSTEM")
ps = ps_mod.particle_system.settings
ps.count = 20
ps.frame_start, ps.frame_end = 1, 1
ps.lifetime = 100
ps.physics_type = "NEWTON"  # they fall under gravity
ps.render_type = "OBJECT"
ps.instance_object = pebble

kit.light("SUN", "sun", (0, 0, 0), (math.radians(40), 0, 0), 1.0)
kit.camera((0, -8, 4), (math.radians(65), 0, 0))
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "warnings.blend"))
print("animation_warnings_scene: wrote", out)
