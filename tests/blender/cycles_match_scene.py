"""Builds the Cycles comparison scene (tests/blender/test_cycles_match.cpp), saves it as
OUT_DIR/scene.blend and renders it with Cycles to OUT_DIR/cycles.exr (linear, Standard view, no
denoising, no clamping, no glossy filter), so that Umbra's render of its export can be compared.

  blender -b --python tests/blender/cycles_match_scene.py -- OUT_DIR [SAMPLES]

One of each light type (point, spot with blend, sun with angle, square area light), a Principled
floor with an image texture, a Diffuse box, a Principled sphere, a grey world, a 35 mm camera.
"""
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene_kit as kit  # noqa: E402

args = kit.script_args()
out = os.path.abspath(args[0])
samples = int(args[1]) if len(args) > 1 else 256
os.makedirs(out, exist_ok=True)
scene = kit.empty_cycles_scene(samples=samples, resolution=(160, 120))
c = scene.cycles
c.transparent_max_bounces = 8
c.blur_glossy = 0

# A 4 x 4 checker texture, saved as an 8-bit sRGB PNG.
img = bpy.data.images.new("checker", 64, 64)
px = []
for y in range(64):
    for x in range(64):
        on = ((x // 16) + (y // 16)) % 2
        px += [0.8, 0.6, 0.3, 1] if on else [0.2, 0.35, 0.6, 1]
img.pixels[:] = px
img.filepath_raw = os.path.join(out, "checker.png")
img.file_format = "PNG"
img.save()

diffuse = kit.diffuse


def principled(name, base=None, roughness=0.5, metallic=0.0, texture=None):
    if os.environ.get("UMBRA_DIFFUSE_ONLY"):
        m = diffuse(name, base or (0.8, 0.8, 0.8))
        if texture:
            t = m.node_tree.nodes.new("ShaderNodeTexImage")
            t.image = texture
            m.node_tree.links.new(t.outputs["Color"], m.node_tree.nodes["Diffuse BSDF"].inputs["Color"])
        return m
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    p = m.node_tree.nodes["Principled BSDF"]
    p.inputs["Roughness"].default_value = roughness
    p.inputs["Metallic"].default_value = metallic
    if base:
        p.inputs["Base Color"].default_value = (*base, 1)
    if texture:
        t = m.node_tree.nodes.new("ShaderNodeTexImage")
        t.image = texture
        m.node_tree.links.new(t.outputs["Color"], p.inputs["Base Color"])
    return m

bpy.ops.mesh.primitive_plane_add(size=10, location=(0, 0, 0))
floor = bpy.context.active_object
floor.name = "floor"
floor.data.materials.append(principled("floor", roughness=0.6, texture=bpy.data.images.load(
    os.path.join(out, "checker.png"))))
bpy.ops.mesh.primitive_cube_add(size=1.2, location=(-1.2, 0.6, 0.6))
box = bpy.context.active_object
box.name = "box"
box.rotation_euler = (0, 0, math.radians(25))
box.data.materials.append(diffuse("box", (0.7, 0.2, 0.15)))
bpy.ops.mesh.primitive_uv_sphere_add(radius=0.7, location=(1.2, -0.4, 0.7), segments=64, ring_count=32)
ball = bpy.context.active_object
ball.name = "ball"
bpy.ops.object.shade_smooth()
ball.data.materials.append(principled("ball", base=(0.3, 0.6, 0.35), roughness=0.4))

def light(kind, name, location, rotation, energy, colour=(1, 1, 1), **kw):
    return kit.light(kind, name, location, rotation, energy, color=colour, **kw)


light("POINT", "point", (2.5, -2.5, 3), (0, 0, 0), 400, (1, 0.85, 0.7), shadow_soft_size=0)
light("SPOT", "spot", (-3, -2, 4), (math.radians(40), 0, math.radians(-55)), 900, (0.7, 0.8, 1),
      shadow_soft_size=0, spot_size=math.radians(50), spot_blend=0.3)
light("SUN", "sun", (0, 0, 10), (math.radians(50), math.radians(10), math.radians(30)), 1.5,
      angle=math.radians(2))
light("AREA", "area", (0.5, 2.5, 2.5), (math.radians(-50), 0, 0), 250, (1, 0.9, 0.8),
      shape="SQUARE", size=1.0)

# Diagnosis: UMBRA_ONLY=point|spot|sun|area|world keeps one light (the others removed).
only = os.environ.get("UMBRA_ONLY")
if only:
    for o in list(scene.collection.objects):
        if o.type == "LIGHT" and o.name != only:
            bpy.data.objects.remove(o)

kit.sky((0.25, 0.3, 0.4), 0.4 if not only or only == "world" else 0.0)

cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
cam.data.lens = 35
cam.location = (6.5, -6.0, 4.8)
scene.collection.objects.link(cam)
direction = -cam.location
cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
scene.camera = cam

bpy.ops.wm.save_as_mainfile(filepath=os.path.join(out, "scene.blend"))
kit.render_exr(os.path.join(out, "cycles.exr"))
print("cycles_match_scene: wrote", out)
