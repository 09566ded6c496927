"""What the Blender test scripts share: an empty scene set up for comparisons with Cycles, simple
materials, lights and cameras, a fluid domain, Blender 3.4's fluid view-layer quirk, the add-on
installed as an artist installs it, and the way a script fails or ends.

The scripts import it from their own folder:
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__))); import scene_kit
"""
import os
import sys
import traceback

import bpy


def script_args():
    return sys.argv[sys.argv.index("--") + 1:]


def empty_cycles_scene(samples=16, resolution=(160, 120), frames=(1, 1), bounces=4):
    """A factory-fresh empty scene rendered by Cycles on the CPU as the comparisons want it: no
    adaptive sampling, denoising, clamping or light threshold; every bounce limit `bounces`;
    the Standard view transform; two threads (the machine's cores)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = samples
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.max_bounces = bounces
    c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = c.volume_bounces = bounces
    c.sample_clamp_direct = c.sample_clamp_indirect = 0
    c.light_sampling_threshold = 0
    c.seed = 1
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.frame_start, scene.frame_end = frames
    return scene


def diffuse(name, colour, emission=0.0):
    """A material of one Diffuse BSDF (or an Emission of that strength)."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.remove(nt.nodes["Principled BSDF"])
    if emission > 0:
        d = nt.nodes.new("ShaderNodeEmission")
        d.inputs["Color"].default_value = (*colour, 1)
        d.inputs["Strength"].default_value = emission
        nt.links.new(d.outputs["Emission"], nt.nodes["Material Output"].inputs["Surface"])
    else:
        d = nt.nodes.new("ShaderNodeBsdfDiffuse")
        d.inputs["Color"].default_value = (*colour, 1)
        nt.links.new(d.outputs["BSDF"], nt.nodes["Material Output"].inputs["Surface"])
    return m


def light(kind, name, location, rotation, energy, **kw):
    data = bpy.data.lights.new(name, kind)
    data.energy = energy
    for k, v in kw.items():
        setattr(data, k, v)
    o = bpy.data.objects.new(name, data)
    o.location = location
    o.rotation_euler = rotation
    bpy.context.scene.collection.objects.link(o)
    return o


def sky(colour, strength):
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (*colour, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = strength
    bpy.context.scene.world = world
    return world


def camera(location, rotation=None, lens=None, name="camera"):
    cam = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    cam.location = location
    if rotation is not None:
        cam.rotation_euler = rotation
    if lens is not None:
        cam.data.lens = lens
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    return cam


def in_casters(obj):
    """Puts `obj` in the collection "Umbra Casters" (alone), as a pipeline would."""
    scene = bpy.context.scene
    casters = bpy.data.collections.get("Umbra Casters")
    if casters is None:
        casters = bpy.data.collections.new("Umbra Casters")
        scene.collection.children.link(casters)
    for coll in list(obj.users_collection):
        coll.objects.unlink(obj)
    casters.objects.link(obj)


def update_view_layer():
    """Blender 3.4 in background mode raises from the first view-layer update after a fluid
    modifier is added (about one run in three): update until it goes through."""
    for _ in range(10):
        try:
            bpy.context.view_layer.update()
            return
        except Exception:
            pass
    bpy.context.view_layer.update()


def gas_domain(obj, cache, resolution, frames):
    """Makes `obj` a gas domain baking an OpenVDB cache of `frames` into `cache`."""
    fl = obj.modifiers.new("Fluid", "FLUID")
    fl.fluid_type = "DOMAIN"
    ds = fl.domain_settings
    ds.domain_type = "GAS"
    ds.resolution_max = resolution
    ds.cache_type = "ALL"
    ds.cache_data_format = "OPENVDB"
    ds.cache_directory = cache
    ds.cache_frame_start, ds.cache_frame_end = frames
    update_view_layer()
    return ds


def principled_volume(name, density, colour):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.remove(nt.nodes["Principled BSDF"])
    pv = nt.nodes.new("ShaderNodeVolumePrincipled")
    pv.inputs["Density"].default_value = density
    pv.inputs["Color"].default_value = (*colour, 1)
    nt.links.new(pv.outputs["Volume"], nt.nodes["Material Output"].inputs["Volume"])
    return m


def bake(domain, cache, frames, who):
    """Bakes the domain's cache; exits naming `who` if fewer than `frames` frames came out."""
    bpy.context.view_layer.objects.active = domain
    with bpy.context.temp_override(object=domain, active_object=domain, scene=bpy.context.scene):
        bpy.ops.fluid.bake_all()
    baked = sorted(f for f in os.listdir(os.path.join(cache, "data")) if f.endswith(".vdb"))
    print("%s: baked %d frames" % (who, len(baked)))
    if len(baked) < frames:
        sys.exit("%s: the bake wrote %d frames, not %d" % (who, len(baked), frames))


def render_exr(path):
    """Renders the current frame with Cycles into a 32-bit float EXR."""
    scene = bpy.context.scene
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


def install_addon(zip_path, umbra, coordinator):
    """Installs and enables the add-on's zip as an artist would; returns its preferences."""
    bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
    bpy.ops.preferences.addon_enable(module="umbra_blender")
    prefs = bpy.context.preferences.addons["umbra_blender"].preferences
    prefs.umbra_path = umbra
    prefs.coordinator = coordinator
    return prefs


def run_script(main, who):
    """Runs main(); any failure is one message and a non-zero exit (Blender would exit 0)."""
    try:
        main()
    except SystemExit:
        raise
    except Exception:
        fail(traceback.format_exc(), who)
    sys.stdout.flush()
    os._exit(0)


def fail(msg, who):
    print("%s: %s" % (who, msg), file=sys.stderr)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(1)
