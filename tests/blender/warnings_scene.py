"""A scene of things the exporter cannot take (tests/blender/test_blender_round_trip.cpp): a Toon
BSDF, a hair system, a fluid domain whose cache was never baked, a Volume object whose file is
missing, and one exportable cube. Saves OUT_DIR/warnings.blend.

  blender -b --python tests/blender/warnings_scene.py -- OUT_DIR
"""
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402

out = os.path.abspath(kit.script_args()[0])
os.makedirs(out, exist_ok=True)
scene = kit.empty_cycles_scene(frames=(1, 2))

bpy.ops.mesh.primitive_cube_add(location=(0, 0, 0))
toon = bpy.context.active_object
toon.name = "toon_cube"
m = bpy.data.materials.new("toon")
m.use_nodes = True
nt = m.node_tree
nt.nodes.remove(nt.nodes["Principled BSDF"])
t = nt.nodes.new("ShaderNodeBsdfToon")
nt.links.new(t.outputs["BSDF"], nt.nodes["Material Output"].inputs["Surface"])
toon.data.materials.append(m)

bpy.ops.mesh.primitive_plane_add(location=(3, 0, 0))
furry = bpy.context.active_object
furry.name = "furry_plane"
ps = furry.modifiers.new("hair", "PARTICLE_SYSTEM")
ps.particle_system.settings.type = "HAIR"
ps.particle_system.settings.count = 10

bpy.ops.mesh.primitive_cube_add(location=(0, 4, 1))
dom = bpy.context.active_object
dom.name = "smoke_domain"
fl = dom.modifiers.new("Fluid", "FLUID")
fl.fluid_type = "DOMAIN"
fl.domain_settings.domain_type = "GAS"
fl.domain_settings.cache_data_format = "OPENVDB"
fl.domain_settings.cache_directory = os.path.join(out, "never_baked")

vol = bpy.data.volumes.new("cloud")
vol.filepath = os.path.join(out, "missing_cloud.vdb")
vo = bpy.data.objects.new("cloud", vol)
scene.collection.objects.link(vo)

kit.light("SUN", "sun", (0, 0, 0), (0, 0, 0), 1.0)
kit.camera((0, -8, 2), (1.45, 0, 0))
kit.update_view_layer()
bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "warnings.blend"))
print("warnings_scene: wrote", out)
