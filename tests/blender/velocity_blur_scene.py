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

args = sys.argv[sys.argv.index("--") + 1:]
out = os.path.abspath(args[0])
frame = int(args[1]) if len(args) > 1 else 10
samples = int(args[2]) if len(args) > 2 else 256
os.makedirs(out, exist_ok=True)
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
c = scene.cycles
c.max_bounces = 4
c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = c.volume_bounces = 4
scene.render.resolution_x, scene.render.resolution_y = 128, 72
scene.render.resolution_percentage = 100
scene.frame_start, scene.frame_end = 1, frame
scene.render.use_motion_blur = True
scene.render.motion_blur_shutter = 1.0
c.motion_blur_position = "CENTER"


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


bpy.ops.mesh.primitive_plane_add(size=40, location=(0, 4, 0), rotation=(math.radians(90), 0, 0))
wall = bpy.context.active_object
wall.name = "wall"
wm = bpy.data.materials.new("wall")
wm.use_nodes = True
nt = wm.node_tree
nt.nodes.remove(nt.nodes["Principled BSDF"])
d = nt.nodes.new("ShaderNodeBsdfDiffuse")
d.inputs["Color"].default_value = (0.5, 0.5, 0.5, 1)
nt.links.new(d.outputs["BSDF"], nt.nodes["Material Output"].inputs["Surface"])
wall.data.materials.append(wm)

# The wind, added before any fluid modifier: Blender 3.4's first view-layer update after one
# (which every bpy.ops call makes) can raise (below).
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
ds.cache_frame_start, ds.cache_frame_end = 1, frame
ds.time_scale = 2.0
ds.alpha = 0.0  # no buoyancy: the wind carries it
ds.beta = 0.0
update_view_layer()
vm = bpy.data.materials.new("smoke")
vm.use_nodes = True
nt = vm.node_tree
nt.nodes.remove(nt.nodes["Principled BSDF"])
pv = nt.nodes.new("ShaderNodeVolumePrincipled")
pv.inputs["Density"].default_value = 15.0
pv.inputs["Color"].default_value = (0.8, 0.8, 0.8, 1)
nt.links.new(pv.outputs["Volume"], nt.nodes["Material Output"].inputs["Volume"])
dom.data.materials.append(vm)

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
update_view_layer()


sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 3.0
sun.rotation_euler = (math.radians(50), 0, math.radians(-30))
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.35, 0.5, 0.8, 1)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.5
scene.world = world

cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
cam.data.lens = 30
cam.location = (0, -7.5, 1.3)
cam.rotation_euler = (math.radians(90), 0, 0)
scene.collection.objects.link(cam)
scene.camera = cam

bpy.context.view_layer.objects.active = dom
with bpy.context.temp_override(object=dom, active_object=dom, scene=scene):
    bpy.ops.fluid.bake_all()
baked = sorted(f for f in os.listdir(os.path.join(out, "cache", "data")) if f.endswith(".vdb"))
print("velocity_blur_scene: baked", len(baked), "frames")
if len(baked) < frame:
    sys.exit("velocity_blur_scene: the bake wrote %d frames, not %d" % (len(baked), frame))
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "wind.blend"))

c.device = "CPU"
c.samples = samples
c.use_adaptive_sampling = False
c.use_denoising = False
c.sample_clamp_direct = c.sample_clamp_indirect = 0
c.seed = 1
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.render.threads_mode = "FIXED"
scene.render.threads = 2
scene.frame_set(frame)
scene.render.filepath = os.path.join(out, "cycles_blur.exr")
bpy.ops.render.render(write_still=True)
scene.render.use_motion_blur = False
scene.render.filepath = os.path.join(out, "cycles_still.exr")
bpy.ops.render.render(write_still=True)
print("velocity_blur_scene: wrote", out)
