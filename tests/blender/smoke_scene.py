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

out = os.path.abspath(sys.argv[sys.argv.index("--") + 1])
os.makedirs(out, exist_ok=True)
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.samples = 16
scene.cycles.max_bounces = 4
c = scene.cycles
c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = c.volume_bounces = 4
scene.render.resolution_x, scene.render.resolution_y = 96, 72
scene.render.resolution_percentage = 100
scene.frame_start, scene.frame_end = 1, 8


def update_view_layer():
    # Blender 3.4 in background mode raises from the first view-layer update after a fluid
    # modifier is added (about one run in three): update until it goes through.
    for _ in range(10):
        try:
            bpy.context.view_layer.update()
            return
        except Exception:
            pass
    bpy.context.view_layer.update()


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
casters = bpy.data.collections.new("Umbra Casters")
scene.collection.children.link(casters)
casters.objects.link(dom)
scene.collection.objects.unlink(dom)
fl = dom.modifiers.new("Fluid", "FLUID")
fl.fluid_type = "DOMAIN"
ds = fl.domain_settings
ds.domain_type = "GAS"
ds.resolution_max = 32
ds.cache_type = "ALL"
ds.cache_data_format = "OPENVDB"
ds.cache_directory = os.path.join(out, "cache")
ds.cache_frame_start, ds.cache_frame_end = 1, 8
ds.time_scale = 2.0  # eight frames of a faster sim: a plume, not a puff
ds.alpha = -2.0  # density buoyancy: smoke rises fast
vm = bpy.data.materials.new("smoke")
vm.use_nodes = True
nt = vm.node_tree
nt.nodes.remove(nt.nodes["Principled BSDF"])
pv = nt.nodes.new("ShaderNodeVolumePrincipled")
pv.inputs["Density"].default_value = 20.0
pv.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1)
nt.links.new(pv.outputs["Volume"], nt.nodes["Material Output"].inputs["Volume"])
dom.data.materials.append(vm)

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
update_view_layer()

sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 3.0
sun.data.angle = math.radians(2)
# Low, from the camera's left: the plume's shadow falls on the floor to the right of it.
sun.rotation_euler = (math.radians(62), 0, math.radians(-70))
scene.collection.objects.link(sun)

world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.35, 0.5, 0.8, 1)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.5
scene.world = world

cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
cam.data.lens = 28
cam.location = (1.5, -7, 1.1)
cam.rotation_euler = (math.radians(86), 0, math.radians(10))
scene.collection.objects.link(cam)
scene.camera = cam

bpy.context.view_layer.objects.active = dom
with bpy.context.temp_override(object=dom, active_object=dom, scene=scene):
    bpy.ops.fluid.bake_all()
baked = sorted(f for f in os.listdir(os.path.join(out, "cache", "data")) if f.endswith(".vdb"))
print("smoke_scene: baked", len(baked), "frames")
if len(baked) < 8:
    sys.exit("smoke_scene: the bake wrote %d frames, not 8" % len(baked))
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "smoke.blend"))

c.device = "CPU"
c.samples = 256
c.use_adaptive_sampling = False
c.use_denoising = False
c.sample_clamp_direct = c.sample_clamp_indirect = 0
c.seed = 1
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.frame_set(8)
scene.render.filepath = os.path.join(out, "cycles.0008.exr")
bpy.ops.render.render(write_still=True)
print("smoke_scene: wrote", out)
