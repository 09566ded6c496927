"""A mantaflow plume blown sideways by a wind force field, for the velocity blur test
(tests/blender/test_blender_animation.cpp): a gas domain (32 cells across) with an inflow
sphere, a wind along +X, baked headless to an OpenVDB cache (frames 1-FRAME), in front of a grey
wall under a sun and a sky. Motion blur is on (a full-frame shutter, centred: a long blur the comparison can see). Saves OUT_DIR/wind.blend
and renders frame FRAME with Cycles (256 samples, every bounce limit 4, no denoising, Standard
view) twice: motion-blurred to OUT_DIR/cycles_blur.exr and as an instant to
OUT_DIR/cycles_still.exr.

  blender -b --python tests/blender/velocity_blur_scene.py -- OUT_DIR [FRAME] [SAMPLES]
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402

args = kit.script_args()
out = os.path.abspath(args[0])
frame = int(args[1]) if len(args) > 1 else 10
samples = int(args[2]) if len(args) > 2 else 256
os.makedirs(out, exist_ok=True)
scene = kit.empty_cycles_scene(samples=samples, resolution=(128, 72), frames=(1, frame))
scene.render.use_motion_blur = True
scene.render.motion_blur_shutter = 1.0
scene.cycles.motion_blur_position = "CENTER"

bpy.ops.mesh.primitive_plane_add(size=40, location=(0, 4, 0), rotation=(math.radians(90), 0, 0))
wall = bpy.context.active_object
wall.name = "wall"
wall.data.materials.append(kit.diffuse("wall", (0.5, 0.5, 0.5)))

# The wind, added before any fluid modifier: Blender 3.4's first view-layer update after one
# (which every bpy.ops call makes) can raise (scene_kit.update_view_layer).
bpy.ops.object.effector_add(type="WIND", location=(-2.5, 0, 1.2),
                            rotation=(0, math.radians(90), 0))
wind = bpy.context.active_object
wind.field.strength = 6.0
wind.field.flow = 0.0

# The domain: 4 x 2 x 2 m; the emitter at its left end, the wind blowing it to the right.
bpy.ops.mesh.primitive_cube_add(size=1, location=(0, 0, 1.2))
dom = bpy.context.active_object
dom.name = "smoke"
dom.scale = (4, 2, 2)
kit.in_casters(dom)
cache = os.path.join(out, "cache")
ds = kit.gas_domain(dom, cache, 32, (1, frame))
ds.time_scale = 2.0
ds.alpha = 0.0  # no buoyancy: the wind carries it
ds.beta = 0.0
dom.data.materials.append(kit.principled_volume("smoke", 15.0, (0.8, 0.8, 0.8)))

bpy.ops.mesh.primitive_uv_sphere_add(radius=0.35, location=(-1.4, 0, 1.2))
src = bpy.context.active_object
src.name = "emitter"
src.hide_render = True
sf = src.modifiers.new("Fluid", "FLUID")
sf.fluid_type = "FLOW"
sf.flow_settings.flow_type = "SMOKE"
sf.flow_settings.flow_behavior = "INFLOW"
sf.flow_settings.flow_source = "MESH"
sf.flow_settings.density = 1.0
sf.flow_settings.use_initial_velocity = True
sf.flow_settings.velocity_coord = (3, 0, 0)
kit.update_view_layer()

kit.light("SUN", "sun", (0, 0, 0), (math.radians(50), 0, math.radians(-30)), 3.0)
kit.sky((0.35, 0.5, 0.8), 0.5)
kit.camera((0, -7.5, 1.3), (math.radians(90), 0, 0), lens=30)

kit.bake(dom, cache, frame, "velocity_blur_scene")
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "wind.blend"))
scene.frame_set(frame)
kit.render_exr(os.path.join(out, "cycles_blur.exr"))
scene.render.use_motion_blur = False
kit.render_exr(os.path.join(out, "cycles_still.exr"))
print("velocity_blur_scene: wrote", out)
