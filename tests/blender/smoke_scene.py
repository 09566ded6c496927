"""A small mantaflow smoke shot for the farm round trip (tests/blender/test_blender_round_trip.cpp):
a gas domain (32 cells across) with a hot inflow sphere, baked headless to an OpenVDB cache for
frames 1-8, over a grey floor, lit by a low sun under a blue sky, seen by a camera that shows the
plume against the sky and its shadow on the floor. The domain is in the collection
"Umbra Casters" (set by script, as a pipeline would). Saves OUT_DIR/smoke.blend, cache in
OUT_DIR/cache, and renders frame 8 with Cycles (CPU, 256 samples, every bounce limit 4, no
denoising, Standard view) to OUT_DIR/cycles.0008.exr: the reference for the smoke's placement
and units.

  blender -b --python tests/blender/smoke_scene.py -- OUT_DIR
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402

out = os.path.abspath(kit.script_args()[0])
os.makedirs(out, exist_ok=True)
scene = kit.empty_cycles_scene(samples=16, resolution=(96, 72), frames=(1, 8))

bpy.ops.mesh.primitive_plane_add(size=80, location=(0, 0, 0))
floor = bpy.context.active_object
floor.name = "floor"
fm = bpy.data.materials.new("floor")
fm.use_nodes = True
fm.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.4, 0.4, 0.4, 1)
fm.node_tree.nodes["Principled BSDF"].inputs["Specular"].default_value = 0.0
fm.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = 1.0
floor.data.materials.append(fm)

# The domain: 2 x 2 x 3 m above the floor; the emitter near its bottom.
bpy.ops.mesh.primitive_cube_add(size=1, location=(0, 0, 1.5))
dom = bpy.context.active_object
dom.name = "smoke"
dom.scale = (2, 2, 3)
kit.in_casters(dom)
cache = os.path.join(out, "cache")
ds = kit.gas_domain(dom, cache, 32, (1, 8))
ds.time_scale = 2.0  # eight frames of a faster sim: a plume, not a puff
ds.alpha = -2.0  # density buoyancy: smoke rises fast
dom.data.materials.append(kit.principled_volume("smoke", 20.0, (0.8, 0.8, 0.8)))

bpy.ops.mesh.primitive_uv_sphere_add(radius=0.4, location=(0, 0, 0.6))
src = bpy.context.active_object
src.name = "emitter"
src.hide_render = True
sf = src.modifiers.new("Fluid", "FLUID")
sf.fluid_type = "FLOW"
sf.flow_settings.flow_type = "SMOKE"
sf.flow_settings.flow_behavior = "INFLOW"
sf.flow_settings.flow_source = "MESH"
sf.flow_settings.density = 1.0
sf.flow_settings.temperature = 2.0
sf.flow_settings.use_initial_velocity = True  # pushed up: a column within eight frames
sf.flow_settings.velocity_coord = (0, 0, 4)
kit.update_view_layer()

# Low, from the camera's left: the plume's shadow falls on the floor to the right of it.
sun = kit.light("SUN", "sun", (0, 0, 0), (math.radians(62), 0, math.radians(-70)), 3.0,
                angle=math.radians(2))
kit.sky((0.35, 0.5, 0.8), 0.5)
kit.camera((1.5, -7, 1.1), (math.radians(86), 0, math.radians(10)), lens=28)

kit.bake(dom, cache, 8, "smoke_scene")
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "smoke.blend"))

scene.cycles.samples = 256
scene.frame_set(8)
kit.render_exr(os.path.join(out, "cycles.0008.exr"))
print("smoke_scene: wrote", out)
