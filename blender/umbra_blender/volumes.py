"""Fluid domains (mantaflow OpenVDB caches) and Volume objects -> Umbra `vdb` media.

A mantaflow cache frame `cache/data/fluid_data_####.vdb` holds density, flame, temperature
(heat), shadow and velocity grids whose index-to-file transform is a plain scale by one voxel
size v (the longest side / resolution_max, in world-scale units), with voxel (0, 0, 0) at the
file's origin. The grid has res_i = max(4, int(side_i / v + 0.5)) cells per axis, which need
not tile the domain exactly (a 2 x 2 x 3 domain at 32: 21 x 21 x 32 cells of 0.09375, 1.97 m
across). Blender and Cycles stretch the cells to fill the domain's bounding box: cell i of axis
a spans [i, i + 1) c_a from the box's corner, c_a = side_a / res_a, and its centre (where
OpenVDB puts the sample) is half a cell in. The medium's transform is therefore
    domain world matrix . translate(box corner) . scale(1 / object scale)
    . translate(c / 2) . scale(c / v)
written in Umbra's axes (the grid's own axes are Blender's). Checked against Cycles on a baked
plume (tests/blender/test_blender_round_trip.cpp): without the stretch the plume sat half a cell
off on the short axes.

The Principled Volume node maps one to one: Density (times the density attribute) is
`density_scale`, Color the albedo (its Color Attribute the `color_grid`, premultiplied for
fluids), Emission Strength x Emission Color an `emission_scale` on the flame grid only when the
node's emission is driven by it, and blackbody from the flame grid exactly as Cycles derives
its temperature: T = Temperature x (ignition + flame x (max temperature - ignition)) where the
flame is above 0.01.
"""

import math
import os

import bpy
import mathutils

from . import animation


def fluid_domain(obj):
    for mod in getattr(obj, "modifiers", []):
        if mod.type == "FLUID" and mod.fluid_type == "DOMAIN":
            return mod
    return None


def principled_volume(obj, owner, ex):
    mat = obj.active_material
    if mat is None or not mat.use_nodes or mat.node_tree is None:
        return None
    for n in mat.node_tree.nodes:
        if n.type == "OUTPUT_MATERIAL" and n.inputs["Volume"].is_linked:
            node = n.inputs["Volume"].links[0].from_node
            if node.type == "PRINCIPLED_VOLUME":
                return node
            ex.warn(owner, "volume node %s is not supported; exported as grey smoke" % node.bl_idname)
            return None
    return None


def sequence_pattern(path, frame):
    """fluid_data_0007.vdb -> fluid_data_####.vdb (the digits of the current frame)."""
    stem, ext = os.path.splitext(path)
    digits = 0
    while digits < len(stem) and stem[len(stem) - 1 - digits].isdigit():
        digits += 1
    if digits == 0:
        return path
    return stem[:len(stem) - digits] + "#" * digits + ext


def medium_from_node(node, ex, owner, fluid):
    m = {"type": "vdb", "grid": "density"}
    if node is None:
        m.update({"density_scale": 5.0 if fluid else 1.0, "albedo": 0.5})
        return m
    def value(name):
        s = node.inputs[name]
        if s.is_linked:
            ex.warn(owner, "Principled Volume input '%s' is linked; its unlinked value is used" % name)
        return s.default_value
    density = value("Density")
    color = value("Color")
    m["density_scale"] = round(float(density), 6)
    m["albedo"] = [round(min(1.0, max(0.0, c)), 6) for c in color[:3]]
    m["g"] = round(float(value("Anisotropy")), 6)
    absorption = value("Absorption Color")
    if any(c > 0 for c in absorption[:3]):
        ex.warn(owner, "Principled Volume absorption colour is not supported; ignored")
    # The attribute names are string inputs of the node in Blender 3.4.
    density_attribute = node.inputs["Density Attribute"].default_value
    color_attribute = node.inputs["Color Attribute"].default_value
    if density_attribute not in ("density", ""):
        m["grid"] = density_attribute
    if color_attribute:
        m["color_grid"] = color_attribute
        if fluid and color_attribute == "color":
            m["color_premultiplied"] = True
    strength = float(value("Emission Strength"))
    if strength > 0:
        ec = value("Emission Color")
        # A constant emission fills the whole grid's region in Cycles; Umbra emits where a grid
        # says so: the flame for fluids.
        if fluid:
            m["emission_grid"] = "flame"
            m["emission_scale"] = [round(strength * c, 6) for c in ec[:3]]
            ex.warn(owner, "volume emission exported as emission_scale x the flame grid")
        else:
            ex.warn(owner, "constant volume emission without a grid is not supported; ignored")
    bb = float(value("Blackbody Intensity"))
    if bb > 0:
        t = float(value("Temperature"))
        if fluid:
            ds = fluid.domain_settings
            lo, hi = ds.flame_ignition, ds.flame_max_temp
            m["temperature_grid"] = "flame"
            m["temperature_scale"] = round(t * (hi - lo), 6)
            m["temperature_offset"] = round(t * lo, 6)
        else:
            attr = node.inputs["Temperature Attribute"].default_value or "temperature"
            m["temperature_grid"] = attr
            m["temperature_scale"] = round(t, 6)
        m["blackbody_intensity"] = round(bb, 6)
        tint = value("Blackbody Tint")
        if any(abs(c - 1) > 1e-6 for c in tint[:3]):
            m["blackbody_tint"] = [round(c, 6) for c in tint[:3]]
    return m


def cache_pattern(ex, obj, name):
    """Copies the object's OpenVDB frames for the shot into assets/NAME/ once; returns their
    file pattern relative to the scene, or None (warned) when there are none."""
    fluid = fluid_domain(obj)
    if fluid is not None:
        ds = fluid.domain_settings
        if ds.domain_type != "GAS":
            ex.warn(obj.name, "liquid domains are not exported (only gas: smoke and fire)")
            return None
        if ds.cache_data_format != "OPENVDB":
            ex.warn(obj.name, "fluid cache format %s: only OpenVDB caches can be exported; "
                    "skipped" % ds.cache_data_format)
            return None
        if ds.use_adaptive_domain:
            ex.warn(obj.name, "adaptive domain: the grid's placement per frame is not exported; "
                    "the full domain box is used")
        data = os.path.join(bpy.path.abspath(ds.cache_directory), "data")
        files = []
        for f in range(ex.first, ex.last + 1):
            p = os.path.join(data, "fluid_data_%04d.vdb" % f)
            if os.path.isfile(p):
                files.append(p)
            else:
                ex.warn(obj.name, "cache frame %d is missing (%s)" % (f, p))
        if not files:
            ex.warn(obj.name, "no baked OpenVDB cache frame found in %s; skipped" % data)
            return None
        for p in files:
            ex.asset(p, folder=name)
        return sequence_pattern(ex.copied[os.path.abspath(files[0])], ex.first)
    vol = obj.data
    path = bpy.path.abspath(vol.filepath, library=vol.library)
    if not vol.is_sequence:
        if not os.path.isfile(path):
            ex.warn(obj.name, "volume file %s is missing; skipped" % path)
            return None
        return ex.asset(path)
    pattern = sequence_pattern(path, ex.scene.frame_current)
    found = None
    for f in range(ex.first, ex.last + 1):
        n = f - vol.frame_start + 1 + vol.frame_offset
        p = pattern.replace("#" * pattern.count("#"), str(n).zfill(pattern.count("#")))
        if os.path.isfile(p):
            copied = ex.asset(p, folder=name)
            found = found or copied
        else:
            ex.warn(obj.name, "volume sequence frame %d is missing (%s)" % (f, p))
    if not found:
        return None
    if vol.frame_start != 1 or vol.frame_offset != 0:
        ex.warn(obj.name, "volume sequence start/offset: frames are taken by scene frame")
    return sequence_pattern(found, ex.scene.frame_current)


def grid_placement(obj, fluid):
    """The map from the grid's file coordinates to the object's local space (the domain box's
    stretch for a fluid: the module's comment), and the velocity scale that makes Umbra's
    velocity blur Cycles' (below)."""
    if fluid is None:
        return mathutils.Matrix.Identity(4), [1.0, 1.0, 1.0]
    ds = fluid.domain_settings
    local = [mathutils.Vector(c) for c in obj.bound_box]
    lo = mathutils.Vector((min(v.x for v in local), min(v.y for v in local), min(v.z for v in local)))
    hi = mathutils.Vector((max(v.x for v in local), max(v.y for v in local), max(v.z for v in local)))
    scale = obj.matrix_world.to_scale()
    extent = mathutils.Vector(((hi - lo).x * scale.x, (hi - lo).y * scale.y, (hi - lo).z * scale.z))
    voxel = max(extent) / max(1, ds.resolution_max)
    res = [max(4, int(e / voxel + 0.5)) for e in extent]
    cell = [e / r for e, r in zip(extent, res)]
    m = (mathutils.Matrix.Translation(lo)
         @ mathutils.Matrix.Diagonal((1 / scale.x, 1 / scale.y, 1 / scale.z, 1))
         @ mathutils.Matrix.Translation((cell[0] / 2, cell[1] / 2, cell[2] / 2))
         @ mathutils.Matrix.Diagonal((cell[0] / voxel, cell[1] / voxel, cell[2] / voxel, 1)))
    # Cycles 3.4 (sync_smoke_volume, volume_shader_motion_blur) moves a domain's lookups by
    # the cache's raw velocity read as object-space units per second times the domain's
    # velocity_scale; Umbra reads the velocity in the file's units, which this placement
    # stretches to local space by c / (s v) on each axis: the per-axis velocity scale undoes
    # that stretch (1 for an unscaled cube). Checked against Cycles in
    # BlenderAnimation.VelocityBlurOfAWindBlownPlumeMatchesCycles.
    return m, [s * voxel / c for c, s in zip(cell, scale)]


def export(ex, obj, matrix):
    """A fluid domain or Volume object on the frame in hand."""
    fluid = fluid_domain(obj)
    name = obj.original.name
    key = ("medium", name)
    uname = ex.name_for(key, name)
    if name not in ex.volume_files:
        ex.volume_files[name] = cache_pattern(ex, obj.original, uname)
    pattern = ex.volume_files[name]
    if pattern is None:
        return
    node = principled_volume(obj, name, ex)
    medium = medium_from_node(node, ex, name, fluid)
    medium["file"] = pattern
    placement, velocity_factor = grid_placement(obj, fluid)
    if ex.shutter:
        blur = velocity_blur(ex, obj, fluid, velocity_factor)
        if blur:
            medium.update(blur)
    ex.placement[key] = placement
    ex.grid_keys.add(key)
    ex.source_of[uname] = name
    ex.object_on_frame(key, uname, {"medium": medium}, matrix @ placement,
                       blurs=animation.object_motion_steps(obj.original) > 0, grid=True)


def velocity_blur(ex, obj, fluid, factor):
    """The velocity grid and scale, as Cycles 3.4 blurs the volume (nothing when it does not)."""
    if animation.object_motion_steps(obj.original) == 0:
        return None
    if fluid is not None:
        ds = fluid.domain_settings
        if ds.velocity_scale <= 0:
            return None
        k = [round(ds.velocity_scale * f, 6) for f in factor]
        return {"velocity_grid": "velocity",
                "velocity_scale": k[0] if k[0] == k[1] == k[2] else k}
    vol = obj.data
    grid = getattr(vol, "velocity_grid", "")
    if not grid:
        return None
    scale = float(getattr(vol, "velocity_scale", 1.0))
    if getattr(vol, "velocity_unit", "SECOND") == "FRAME":
        # Cycles 3.4 moves FRAME velocities by v over the whole shutter, whatever its length.
        length = ex.shutter[1] - ex.shutter[0]
        scale = scale * ex.fps / length if length > 0 else 0
    return {"velocity_grid": grid, "velocity_scale": round(scale, 6)} if scale > 0 else None
