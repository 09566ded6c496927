"""Blender scene -> Umbra scene JSON and an assets folder, for every frame of a shot.

The one place where Blender's conventions become Umbra's:
  * axes: Blender is Z-up, Umbra Y-up; a point (x, y, z) becomes (x, z, -y) (`to_umbra`), once,
    here, for every position, direction and transform written;
  * units: light powers are converted so that Umbra matches Cycles' brightness (factors below,
    each from Cycles 3.4's light code, and checked by tests/blender/test_blender_round_trip.cpp);
  * the camera's sensor fit becomes Umbra's vertical field of view;
  * time: the scene is evaluated as Blender renders it (a render depsgraph: render visibility,
    render modifier levels) at every frame of the range and, with motion blur, at every motion
    step of each frame's shutter as Cycles 3.4 places them; what changes becomes keyframes
    (animation.py), deforming meshes per-frame files (meshes.py).

Anything that cannot be exported is reported as one warning line per object naming what was
skipped; nothing is dropped silently.
"""

import hashlib
import math
import os
import shutil

import bpy
import mathutils

from . import animation, meshes

CASTERS_COLLECTION = "Umbra Casters"
CATCHERS_COLLECTION = "Umbra Catchers"

# Blender Z-up -> Umbra Y-up: x stays, Blender's up (z) becomes y, Blender's forward (y) is -z.
AXES = mathutils.Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))
AXES_INV = AXES.inverted()


def to_umbra(v):
    """A Blender point or direction (3-vector) in Umbra's axes."""
    return [v[0], v[2], -v[1]]


def matrix_to_umbra(m):
    """A Blender object-to-world matrix as an Umbra object-to-world matrix (Umbra's axes on both
    sides: the object's local axes are converted too, so local geometry written in Umbra's axes
    lands where Blender shows it)."""
    return AXES @ m @ AXES_INV


def rows(m):
    return [[round(m[r][c], 9) for c in range(4)] for r in range(4)]


def flat_matrix(m):
    """A Blender matrix as the scene format's row-major 16 numbers, in Umbra's axes."""
    u = matrix_to_umbra(m)
    return [round(u[r][c], 9) for r in range(4) for c in range(4)]


def frame_digits(pattern_width, frame):
    """The digits a `#` run of that width becomes (core/scene/sequence.cpp)."""
    return ("-%0*d" % (pattern_width, -frame)) if frame < 0 else ("%0*d" % (pattern_width, frame))


def frame_list_text(frames):
    """[1, 2, 3, 7] -> "frames 1-3, 7"."""
    runs = []
    for f in frames:
        if runs and f == runs[-1][1] + 1:
            runs[-1][1] = f
        else:
            runs.append([f, f])
    text = ", ".join("%d" % a if a == b else "%d-%d" % (a, b) for a, b in runs)
    return ("frame " if len(frames) == 1 else "frames ") + text


def sanitized(name):
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "object"


class Exporter:
    def __init__(self, scene, out_json, frames=None):
        self.scene = scene
        self.out_json = os.path.abspath(out_json)
        self.out_dir = os.path.dirname(self.out_json)
        self.assets = os.path.join(self.out_dir, "assets")
        r = scene.render
        if frames is None:
            frames = (scene.frame_start, scene.frame_end)
        self.first, self.last = int(frames[0]), int(frames[1])
        if self.last < self.first:
            raise RuntimeError("frames %d-%d: the last frame is before the first"
                               % (self.first, self.last))
        self.step = max(1, int(scene.frame_step))
        self.frame_list = list(range(self.first, self.last + 1, self.step))
        self.fps = r.fps / r.fps_base
        self.engine = r.engine  # the artist's (the export renders with its own)
        self.shutter = animation.shutter(scene)
        self.warnings = []
        self.materials = {}  # name -> dict, this frame's
        self.copied = {}
        self.written = set()  # absolute paths of the files this export wrote
        self.names = {}  # entity key -> Umbra name (stable over the shot)
        self.taken = set()
        self.tracks = animation.Tracks()  # (entity key, field) -> samples over time
        self.objects = {}  # entity key -> {"name", "order"}: the scene's objects
        self.lights = {}  # entity key -> order: the scene's lights
        self.frame_meshes = {}  # entity key -> (object, MeshData, slot) of the frame in hand
        self.volume_files = {}  # object name -> file pattern (or None: skipped)
        self.source_of = {}  # Umbra object name -> Blender object name (roles)
        self.light_objects = set()  # Umbra object names that are Blender lights
        self.present = {}  # entity key -> the frames it is on
        self.frame = self.first
        self.time = float(self.first)

    # ---- messages -------------------------------------------------------------------------
    def warn(self, obj_name, what):
        line = "%s: %s" % (obj_name, what)
        if line not in self.warnings:
            self.warnings.append(line)

    def warn_on_frame(self, obj_name, what):
        """A warning that may hold on many frames: one line, naming them ("%s" in `what`)."""
        self.frame_warnings.setdefault((obj_name, what), set()).add(self.frame)

    def name_for(self, key, base):
        """The Umbra name of an entity, the same on every frame."""
        if key in self.names:
            return self.names[key]
        n, i = sanitized(base), 1
        while n in self.taken:
            i += 1
            n = "%s.%d" % (sanitized(base), i)
        self.taken.add(n)
        self.names[key] = n
        return n

    def unique(self, name):
        return self.name_for(("file", name, len(self.names)), name)

    # ---- assets ---------------------------------------------------------------------------
    def asset(self, path, folder=None):
        """Copies a file into assets/ (or assets/FOLDER/, for a sequence: its frames keep their
        names, so the frame digits stay where the pattern finds them) once per export; returns
        its path relative to the scene file. Names are unique within this export; a file left
        by an earlier export to the same folder is overwritten, not dodged (a re-export keeps
        its names), and not copied again when it is already the same size and age."""
        path = os.path.abspath(bpy.path.abspath(path))
        if path in self.copied:
            return self.copied[path]
        where = os.path.join(self.assets, folder) if folder else self.assets
        os.makedirs(where, exist_ok=True)
        base = os.path.basename(path)
        dest, i = os.path.join(where, base), 1
        while os.path.abspath(dest) in self.written and os.path.abspath(dest) != path:
            stem, ext = os.path.splitext(base)
            i += 1
            dest = os.path.join(where, "%s.%d%s" % (stem, i, ext))
        dest = os.path.abspath(dest)
        self.written.add(dest)
        if dest != path:
            src = os.stat(path)
            try:
                old = os.stat(dest)
                same = old.st_size == src.st_size and int(old.st_mtime) == int(src.st_mtime)
            except OSError:
                same = False
            if not same:
                shutil.copy2(path, dest)
        rel = os.path.relpath(dest, self.out_dir).replace(os.sep, "/")
        self.copied[path] = rel
        return rel

    def image_file(self, image, owner):
        """An image datablock as a file Umbra can read (packed or generated images are saved)."""
        if image.source == "FILE" and image.filepath and not image.packed_file:
            path = bpy.path.abspath(image.filepath, library=image.library)
            if os.path.isfile(path):
                return self.asset(path)
            self.warn(owner, "image '%s' not found at %s; skipped" % (image.name, path))
            return None
        key = ("image", image.original.name if image.original else image.name)
        if key in self.saved:
            return self.saved[key]
        os.makedirs(self.assets, exist_ok=True)
        dest = os.path.join(self.assets, self.name_for(key, image.name) + ".png")
        try:
            image.save_render(dest, scene=self.scene)
        except RuntimeError as e:
            self.warn(owner, "image '%s' could not be saved (%s); skipped" % (image.name, e))
            self.saved[key] = None
            return None
        self.saved[key] = os.path.relpath(dest, self.out_dir).replace(os.sep, "/")
        return self.saved[key]

    # ---- materials ------------------------------------------------------------------------
    def texture_input(self, socket, owner, colour):
        """A socket's value, or an Umbra texture binding if an Image Texture drives it."""
        if socket.is_linked:
            link = socket.links[0]
            node = link.from_node
            if node.type == "TEX_IMAGE" and node.image is not None:
                f = self.image_file(node.image, owner)
                if f is None:
                    return None
                b = {"texture": f}
                space = node.image.colorspace_settings.name
                if colour:
                    b["colorspace"] = "linear" if space in ("Non-Color", "Linear", "Raw") else "srgb"
                if not colour and link.from_socket.name == "Alpha":
                    b["channel"] = "a"
                if node.extension not in ("REPEAT",):
                    self.warn(owner, "image '%s': extension %s exported as REPEAT"
                              % (node.image.name, node.extension))
                return b
            self.warn(owner, "input '%s' is driven by a %s node, which Umbra does not evaluate; "
                      "its unlinked value is used" % (socket.name, node.bl_idname))
        v = socket.default_value
        if colour:
            return [round(v[0], 6), round(v[1], 6), round(v[2], 6)]
        return round(float(v), 6)

    def normal_map(self, socket, owner):
        if not socket.is_linked:
            return None
        node = socket.links[0].from_node
        if node.type == "NORMAL_MAP" and node.inputs["Color"].is_linked:
            img = node.inputs["Color"].links[0].from_node
            if img.type == "TEX_IMAGE" and img.image is not None:
                f = self.image_file(img.image, owner)
                if f:
                    if node.space != "TANGENT":
                        self.warn(owner, "normal map in %s space exported as tangent space" % node.space)
                    return {"texture": f, "strength": round(node.inputs["Strength"].default_value, 6)}
        self.warn(owner, "normal input driven by a %s node is not supported; skipped" % node.bl_idname)
        return None

    def surface_node(self, material):
        if not material.use_nodes or material.node_tree is None:
            return None
        out = None
        for n in material.node_tree.nodes:
            if n.type == "OUTPUT_MATERIAL" and (n.is_active_output or out is None):
                out = n
        if out is None or not out.inputs["Surface"].is_linked:
            return None
        return out.inputs["Surface"].links[0].from_node

    def material(self, material, owner):
        """The name of the Umbra material for a Blender material (exported once)."""
        if material is None:
            key = "__default"
            if key not in self.materials:
                self.materials[key] = {"type": "diffuse", "albedo": 0.8}
            return key
        key = self.unique_material_name(material)
        if key in self.materials:  # exported already on this frame
            return key
        node = self.surface_node(material)
        m = None
        if node is None:
            c = material.diffuse_color
            m = {"type": "diffuse", "albedo": [c[0], c[1], c[2]]}
        elif node.type == "BSDF_PRINCIPLED":
            m = {"type": "principled"}
            names = [("base_color", "Base Color", True), ("metallic", "Metallic", False),
                     ("specular", "Specular", False), ("specular_tint", "Specular Tint", False),
                     ("roughness", "Roughness", False), ("sheen", "Sheen", False),
                     ("sheen_tint", "Sheen Tint", False), ("clearcoat", "Clearcoat", False),
                     ("clearcoat_roughness", "Clearcoat Roughness", False), ("ior", "IOR", False),
                     ("transmission", "Transmission", False),
                     ("transmission_roughness", "Transmission Roughness", False),
                     ("emission", "Emission", True), ("emission_strength", "Emission Strength", False),
                     ("alpha", "Alpha", False)]
            for key_u, key_b, colour in names:
                v = self.texture_input(node.inputs[key_b], owner, colour)
                if v is not None:
                    m[key_u] = v
            m["ior"] = max(1.0001, min(4.0, m["ior"])) if isinstance(m["ior"], float) else m["ior"]
            if node.inputs["Anisotropic"].default_value != 0 or node.inputs["Anisotropic"].is_linked:
                self.warn(owner, "Principled anisotropy is not supported; exported as isotropic")
            if node.inputs["Subsurface"].default_value > 0:
                self.warn(owner, "Principled subsurface scattering is not supported; exported without")
            m["anisotropic"] = 0
            nm = self.normal_map(node.inputs["Normal"], owner)
            if nm:
                m["normal_map"] = nm
            if isinstance(m.get("emission"), list) and not any(m["emission"]):
                del m["emission"]
                m.pop("emission_strength", None)
        elif node.type == "BSDF_DIFFUSE":
            m = {"type": "diffuse", "albedo": self.texture_input(node.inputs["Color"], owner, True)}
            if node.inputs["Roughness"].default_value > 0:
                self.warn(owner, "Diffuse BSDF roughness (Oren-Nayar) exported as Lambertian")
        elif node.type == "BSDF_GLOSSY":
            m = {"type": "conductor", "albedo": self.texture_input(node.inputs["Color"], owner, True),
                 "roughness": self.texture_input(node.inputs["Roughness"], owner, False)}
        elif node.type == "BSDF_GLASS":
            m = {"type": "dielectric",
                 "transmittance": self.texture_input(node.inputs["Color"], owner, True),
                 "roughness": self.texture_input(node.inputs["Roughness"], owner, False),
                 "ior": max(1.0001, min(4.0, node.inputs["IOR"].default_value))}
        elif node.type == "EMISSION":
            c = node.inputs["Color"].default_value
            s = node.inputs["Strength"].default_value
            if node.inputs["Color"].is_linked:
                self.warn(owner, "a textured Emission node is exported with its unlinked colour")
            # Cycles' mesh lights emit from both sides.
            m = {"type": "emission", "radiance": [c[0] * s, c[1] * s, c[2] * s], "two_sided": True}
        else:
            self.warn(owner, "material '%s': surface node %s is not supported; exported as grey "
                      "diffuse" % (material.name, node.bl_idname))
            m = {"type": "diffuse", "albedo": 0.8}
        self.materials[key] = m
        return key

    def unique_material_name(self, material):
        return "mat_" + "".join(ch if ch.isalnum() or ch in "-_" else "_"
                                for ch in material.original.name)

    # ---- world ----------------------------------------------------------------------------
    def world(self, world):
        """The world on this frame as an environment light entry, or None."""
        if world is None:
            return None
        if not world.use_nodes or world.node_tree is None:
            c = world.color
            return {"name": "world", "type": "environment", "radiance": [c[0], c[1], c[2]]}
        out = None
        for n in world.node_tree.nodes:
            if n.type == "OUTPUT_WORLD" and (n.is_active_output or out is None):
                out = n
        if out is None or not out.inputs["Surface"].is_linked:
            return None
        bg = out.inputs["Surface"].links[0].from_node
        if bg.type != "BACKGROUND":
            self.warn("World", "surface node %s is not supported; no environment" % bg.bl_idname)
            return None
        strength = bg.inputs["Strength"].default_value
        col = bg.inputs["Color"]
        if not col.is_linked:
            c = col.default_value
            return {"name": "world", "type": "environment",
                    "radiance": [c[0] * strength, c[1] * strength, c[2] * strength]}
        env = col.links[0].from_node
        if env.type != "TEX_ENVIRONMENT" or env.image is None:
            self.warn("World", "colour driven by %s; exported as its unlinked value" % env.bl_idname)
            c = col.default_value
            return {"name": "world", "type": "environment",
                    "radiance": [c[0] * strength, c[1] * strength, c[2] * strength]}
        if env.projection != "EQUIRECTANGULAR":
            self.warn("World", "environment projection %s is not supported; exported as "
                      "equirectangular" % env.projection)
        rotation = 0.0
        if env.inputs["Vector"].is_linked:
            mapping = env.inputs["Vector"].links[0].from_node
            if mapping.type == "MAPPING":
                r = mapping.inputs["Rotation"].default_value
                rotation = math.degrees(r[2])
                if abs(r[0]) > 1e-6 or abs(r[1]) > 1e-6:
                    self.warn("World", "environment rotation about X/Y ignored (only Z is exported)")
            else:
                self.warn("World", "environment vector from %s ignored" % mapping.bl_idname)
        f = self.environment_exr(env.image)
        if f is None:
            return None
        # Blender's equirectangular image centre looks along +X (Z-up) and Umbra's along +Z
        # (Y-up): a quarter turn about Umbra's +Y, then the mapping's turn about Blender's +Z
        # (Umbra's +Y). The sign: Mapping rotates the lookup vector, the inverse of the image.
        return {"name": "world", "type": "environment", "file": f, "scale": strength,
                "transform": {"rotate": {"axis": [0, 1, 0], "angle": 90 + rotation}}}

    def environment_exr(self, image):
        path = bpy.path.abspath(image.filepath, library=image.library) if image.filepath else ""
        if path.lower().endswith(".exr") and os.path.isfile(path) and not image.packed_file:
            return self.asset(path)
        key = ("environment", image.original.name if image.original else image.name)
        if key in self.saved:
            return self.saved[key]
        os.makedirs(self.assets, exist_ok=True)
        dest = os.path.join(self.assets, self.name_for(key, image.name) + ".exr")
        s = self.scene.render.image_settings
        old = (s.file_format, s.color_depth)
        try:
            s.file_format = "OPEN_EXR"
            s.color_depth = "32"
            image.save_render(dest, scene=self.scene)
        except RuntimeError as e:
            self.warn("World", "environment image '%s' could not be converted (%s)" % (image.name, e))
            self.saved[key] = None
            return None
        finally:
            s.file_format, s.color_depth = old
        self.saved[key] = os.path.relpath(dest, self.out_dir).replace(os.sep, "/")
        return self.saved[key]

    # ---- files that may change per frame -----------------------------------------------
    def series(self, key, name, ext):
        s = self.file_series.get(key)
        if s is None:
            s = self.file_series[key] = FileSeries(name, ext, self.store)
        return s

    # ---- meshes ---------------------------------------------------------------------------
    def mesh_data(self, obj):
        """The evaluated mesh of `obj`, extracted again only when Blender re-evaluated its
        geometry since the last extraction (depsgraph updates)."""
        name = obj.original.name
        if name not in self.dirty and name in self.last_data:
            return self.last_data[name]
        data = meshes.extract(obj, previous=self.last_data.get(name) or self.last_weld.get(name))
        if data is not None:
            self.last_weld[name] = data
        self.dirty.discard(name)
        self.last_data[name] = data
        return data

    def mesh_object(self, obj, matrix):
        name = obj.original.name
        if self.unchanged(name):
            # Nothing of it was evaluated again: this frame holds what the last one wrote.
            for key, uname, mname, material, blurs, data, slot, flat in self.frame_cache[name]:
                self.materials.setdefault(mname, material)
                self.frame_meshes[key] = (obj, data, slot)
                self.series(key, uname, "ply").put(self.frame, data.digest(slot), None)
                self.present.setdefault(key, set()).add(self.frame)
                self.tracks.record((key, "material"), self.frame, mname)
                self.tracks.record((key, "transform"), self.frame, flat)
            return
        self.frame_cache.pop(name, None)
        data = self.mesh_data(obj)
        if data is None:
            return  # no faces (a curve without a bevel, a mesh of edges): Cycles shows nothing
        if abs(matrix.determinant()) < 1e-18:
            self.warn_on_frame(name, "scaled to zero on %s: hidden there")
            return
        slots = sorted(data.slots)
        for slot in slots:
            material = obj.material_slots[slot].material if slot < len(obj.material_slots) else None
            mname = self.material(material, name)
            key = ("mesh", name, slot)
            label = name if len(slots) == 1 else "%s.%s" % (name, mname)
            uname = self.name_for(key, label)
            self.source_of[uname] = name
            self.frame_meshes[key] = (obj, data, slot)
            self.series(key, uname, "ply").put(self.frame, data.digest(slot),
                                              meshes.writer(data, slot))
            blurs = animation.object_motion_steps(obj.original) > 0
            self.object_on_frame(key, uname, {"material": mname}, matrix, blurs=blurs)
            self.frame_cache.setdefault(name, []).append(
                (key, uname, mname, self.materials[mname], blurs, data, slot,
                 self.tracks.samples[(key, "transform")][-1][1]))

    def unchanged(self, name):
        """Whether Blender evaluated nothing of object `name` again since the last frame (its
        transform, its geometry, any material): the depsgraph's updates since then name it."""
        return (name in self.frame_cache and name not in self.moved and name not in self.dirty
                and not self.materials_changed)

    def object_on_frame(self, key, uname, fields, matrix, blurs=True, grid=False):
        """Records an object present on this frame: its fields (held per frame) and its
        transform (sampled at the motion steps too when it blurs). `matrix` is the world
        matrix of what the object's file holds; a grid's file is in Blender's axes (`grid`),
        a mesh's in Umbra's."""
        self.present.setdefault(key, set()).add(self.frame)
        if key not in self.objects:
            self.objects[key] = {"name": uname, "order": len(self.objects)}
        for k, v in fields.items():
            self.tracks.record((key, k), self.frame, v)
        if grid:
            self.grid_keys.add(key)
        self.tracks.record((key, "transform"), self.frame, {"matrix": self.flat(key, matrix)})
        if not blurs:
            self.held.add(key)

    def flat(self, key, m):
        if key in self.grid_keys:
            u = AXES @ m
            return [round(u[r][c], 9) for r in range(4) for c in range(4)]
        return flat_matrix(m)

    def step_motion(self, depsgraph, k, t):
        """Motion step k (time t) of the frame in hand: what blurs moves (transforms, the
        camera, deforming meshes); the rest keeps the frame's value (held)."""
        for inst in depsgraph.object_instances:
            if inst.is_instance:
                continue
            obj = inst.object
            name = obj.original.name
            m = inst.matrix_world
            for key in self.keys_of.get(name, ()):
                if key[0] == "inst" or key in self.held or key not in self.objects:
                    continue
                if self.frame not in self.present.get(key, ()):
                    continue
                if abs(m.determinant()) < 1e-18:
                    continue
                self.tracks.record((key, "transform"), t, {"matrix": self.place(key, m)})
                if key[0] == "mesh" and key in self.frame_meshes and self.deform_blur(obj):
                    self.deformation_step(key, obj, k)
        self.step_data.clear()
        cam = self.frame_camera
        if cam is not None and cam.name in depsgraph.objects:
            self.tracks.record((("camera",), "value"), t, self.camera(depsgraph.objects[cam.name]))

    def place(self, key, m):
        """The object transform written for entity `key` at matrix_world m."""
        extra = self.placement.get(key)
        return self.flat(key, m @ extra if extra is not None else m)

    def deform_blur(self, obj):
        c = getattr(obj.original, "cycles", None)
        return c is None or getattr(c, "use_deform_motion", True)

    def deformation_step(self, key, obj, k):
        """The mesh of entity `key` at motion step k, welded as the frame's (the same vertices
        in the same order), or the frame's own mesh when its topology changed within the
        shutter. Extracted only where Blender re-evaluated the geometry at this step."""
        _, frame_data, slot = self.frame_meshes[key]
        name = obj.original.name
        if name in self.step_data:
            data = self.step_data[name]
        elif name in self.flagged:
            data = meshes.extract(obj, weld_from=frame_data)
            self.dirty.add(name)  # the next frame extracts (and welds) its own mesh again
            self.last_data.pop(name, None)
            if data is None or data.topology != frame_data.topology or not data.slots:
                self.warn_on_frame(name, "its topology changes within the shutter on %s: no "
                                   "deformation blur there")
                data = frame_data
            self.step_data[name] = data
        else:
            data = self.previous_step.get(name, frame_data)
        self.next_previous[name] = data
        if slot not in data.slots:
            data = frame_data
        if data.digest(slot) != frame_data.digest(slot):
            self.deforming.add(key)
        self.step_series.setdefault(key, {}).setdefault(self.frame, {})[k] = (
            data.digest(slot), meshes.writer(data, slot))

    # ---- instances (particles, collection instances) ---------------------------------
    def instances(self, parent, proto, matrices):
        pname = proto.original.name
        owner = "%s (instances of %s)" % (parent, pname) if parent else pname
        if proto.type not in ("MESH", "CURVE", "SURFACE", "META", "FONT"):
            self.warn(owner, "instanced %s objects are not exported; skipped" % proto.type)
            return
        data = self.mesh_data(proto)
        if data is None:
            self.warn(owner, "instanced %s without a mesh result; skipped" % proto.type)
            return
        good = [m for m in matrices if abs(m.determinant()) > 1e-18]
        if not good:
            return
        lines = ["umbra-instances 1"]
        for m in good:
            u = matrix_to_umbra(m)
            lines.append(" ".join("%.9g" % u[r][c] for r in range(3) for c in range(4)))
        text = ("\n".join(lines) + "\n").encode("ascii")
        digest = hashlib.blake2b(text, digest_size=16).hexdigest()
        slots = sorted(data.slots)
        for slot in slots:
            material = proto.material_slots[slot].material if slot < len(proto.material_slots) else None
            mname = self.material(material, pname)
            if self.materials[mname].get("type") == "emission" or self.materials[mname].get("emission"):
                self.warn(owner, "emissive instances are not supported (each would be a light); "
                          "skipped")
                continue
            key = ("inst", parent, pname, slot)
            label = "%s.%s" % (parent or "instances", pname)
            uname = self.name_for(key, label if len(slots) == 1 else "%s.%s" % (label, mname))
            self.source_of[uname] = parent or pname
            self.series(key, uname, "ply").put(self.frame, data.digest(slot),
                                              meshes.writer(data, slot))
            self.series(key + ("list",), uname, "inst").put(self.frame, digest,
                                                            lambda p, t=text: _write_bytes(p, t))
            self.present.setdefault(key, set()).add(self.frame)
            if key not in self.objects:
                self.objects[key] = {"name": uname, "order": len(self.objects)}
            self.tracks.record((key, "material"), self.frame, mname)
            self.instance_keys.add(key)
        if self.shutter and len(good) > 0:
            self.moving_instances.setdefault(owner, []).append((self.frame, digest))

    # ---- lights ---------------------------------------------------------------------------
    def light(self, obj, matrix):
        light = obj.data
        name = obj.original.name
        c = light.color
        key = ("light", name)
        pos = to_umbra(matrix.to_translation())
        axis = (matrix.to_3x3() @ mathutils.Vector((0, 0, -1))).normalized()
        if light.type in ("POINT", "SPOT"):
            # Cycles 3.4: radiance P C / (4 pi * pi r^2) over a disk of radius r facing the
            # shading point, i.e. intensity P C / (4 pi) whatever r.
            k = light.energy / (4 * math.pi)
            entry = {"name": self.name_for(key, name), "position": pos, "intensity": [c[0] * k, c[1] * k, c[2] * k]}
            if light.shadow_soft_size > 0:
                self.warn(name, "light radius %.3g exported as a point (sharp shadows)"
                          % light.shadow_soft_size)
            if light.type == "POINT":
                entry["type"] = "point"
            else:
                entry["type"] = "spot"
                entry["target"] = [pos[i] + v for i, v in enumerate(to_umbra(axis))]
                # Blender's spot: cone of full angle spot_size, blend as Cycles 3.4 computes it.
                entry["cone_angle"] = round(math.degrees(light.spot_size) / 2, 6)
                entry["blender_blend"] = round(light.spot_blend, 6)
            self.light_on_frame(key, entry)
        elif light.type == "SUN":
            entry = {"name": self.name_for(key, name), "type": "directional",
                     "direction": to_umbra(axis),
                     "irradiance": [c[0] * light.energy, c[1] * light.energy, c[2] * light.energy],
                     "angle": round(math.degrees(light.angle), 6)}
            self.light_on_frame(key, entry)
        elif light.type == "AREA":
            # A one-sided emitter facing the light's -Z, of radiance P C / (4 A) (Cycles 3.4), A
            # its world-space area (the object's scale counts). The unit shape is written once
            # and sized by the transform, so an animated size is a keyframed transform.
            sx = light.size
            sy = light.size_y if light.shape in ("RECTANGLE", "ELLIPSE") else light.size
            round_shape = light.shape in ("DISK", "ELLIPSE")
            ax = matrix.to_3x3() @ mathutils.Vector((sx, 0, 0))
            ay = matrix.to_3x3() @ mathutils.Vector((0, sy, 0))
            area = ax.length * ay.length * (math.pi / 4 if round_shape else 1)
            if area <= 0:
                self.warn_on_frame(name, "area light of zero size on %s: hidden there")
                return
            k = light.energy / (4 * area)
            if light.spread < math.pi - 1e-4:
                self.warn(name, "area light spread %.1f deg exported as 180"
                          % math.degrees(light.spread))
            key = ("area", name)
            uname = self.name_for(key, name)
            mname = "light_" + uname
            self.materials[mname] = {"type": "emission", "radiance": [c[0] * k, c[1] * k, c[2] * k]}
            shape = "disk" if round_shape else "square"
            self.area_shapes[key] = shape
            self.placement[key] = mathutils.Matrix.Diagonal((sx, sy, 1, 1))
            # Cycles' lights are invisible to camera rays, and Cycles 3.4 does not blur lights.
            self.object_on_frame(key, uname, {"material": mname},
                                 matrix @ self.placement[key], blurs=False)
            self.light_objects.add(uname)
            self.source_of[uname] = name
        else:
            self.warn(name, "light type %s is not supported; skipped" % light.type)

    def light_on_frame(self, key, entry):
        self.present.setdefault(key, set()).add(self.frame)
        if key not in self.lights:
            self.lights[key] = len(self.lights)
        for k, v in entry.items():
            self.tracks.record((key, k), self.frame, v)

    # ---- camera and render ----------------------------------------------------------------
    def active_camera(self, frame):
        """The camera of `frame`: the last timeline marker with a camera at or before it (before
        the first, the first one's), else the scene's camera, as Blender switches them."""
        marked = sorted((m.frame, m.camera) for m in self.scene.timeline_markers if m.camera)
        if not marked:
            return self.scene.camera
        cam = marked[0][1]
        for f, c in marked:
            if f <= frame:
                cam = c
        return cam

    def camera(self, cam):
        m = cam.matrix_world.normalized()
        eye = m.to_translation()
        forward = (m.to_3x3() @ mathutils.Vector((0, 0, -1))).normalized()
        up = (m.to_3x3() @ mathutils.Vector((0, 1, 0))).normalized()
        d = cam.data
        if d.type != "PERSP":
            self.warn(cam.original.name, "camera type %s exported as perspective" % d.type)
        w, h = self.resolution()
        if d.sensor_fit == "VERTICAL":
            tan_half = d.sensor_height / 2 / d.lens
        elif d.sensor_fit == "HORIZONTAL" or w > h:
            tan_half = d.sensor_width / 2 / d.lens * h / w
        else:
            tan_half = d.sensor_width / 2 / d.lens
        c = {"eye": to_umbra(eye), "target": to_umbra(eye + forward), "up": to_umbra(up),
             "fov": round(math.degrees(2 * math.atan(tan_half)), 6)}
        if abs(d.shift_x) > 1e-6 or abs(d.shift_y) > 1e-6:
            self.warn(cam.original.name, "lens shift is not supported; exported centred")
        # Written with depth of field off too (a lens of radius 0), so that cameras switched by
        # markers, or a keyed depth of field, keep one structure that keyframes can hold.
        dist = d.dof.focus_distance
        if d.dof.focus_object is not None:
            dist = abs(forward.dot(d.dof.focus_object.matrix_world.to_translation() - eye))
        c["lens_radius"] = (d.lens * 1e-3 / (2 * max(d.dof.aperture_fstop, 1e-5))
                            if d.dof.use_dof else 0.0)
        c["focus_distance"] = max(dist, 1e-6)
        return c

    def max_depth(self):
        """Cycles counts bounces after the first hit (0 = direct light only), Umbra scattering
        events (1 = direct light only): max_depth = max_bounces + 1. Cycles' per-kind limits
        (diffuse, glossy, transmission, volume) have no Umbra equivalent; a volume limit below
        the total is reported, since Cycles' default of 0 makes its smoke single-scattering."""
        if self.engine != "CYCLES":
            return 8
        c = self.scene.cycles
        if self.has_media and c.volume_bounces < c.max_bounces:
            self.warn("render", "Cycles volume bounces (%d) below max bounces (%d): Umbra's "
                      "smoke scatters up to %d times, as every other path"
                      % (c.volume_bounces, c.max_bounces, c.max_bounces + 1))
        return int(c.max_bounces) + 1

    def resolution(self):
        r = self.scene.render
        return (max(1, r.resolution_x * r.resolution_percentage // 100),
                max(1, r.resolution_y * r.resolution_percentage // 100))

    def samples(self):
        if self.engine == "CYCLES":
            return int(self.scene.cycles.samples)
        return 64

    def pixel_filter(self):
        """Cycles 3.4's pixel filter (scene/film.cpp filter_table): Blackman-Harris of width w is
        the window over [-w, w], Umbra's of radius w; a box of width w spans [-w/2, w/2]; a
        Gaussian of width w has sigma w/4, Umbra's of radius 3/4 w (cut at 3 sigma instead of
        6: the tail holds 0.3% of it)."""
        if self.engine != "CYCLES":
            return None
        c = self.scene.cycles
        w = float(c.filter_width)
        kind = c.pixel_filter_type
        if kind == "BLACKMAN_HARRIS":
            return {"type": "blackman-harris", "radius": round(min(8.0, max(0.1, w)), 6)}
        if kind == "BOX":
            return {"type": "box", "radius": round(min(8.0, max(0.1, w / 2)), 6)}
        return {"type": "gaussian", "radius": round(min(8.0, max(0.1, 0.75 * w)), 6)}

    def motion_settings(self):
        """render.shutter and render.motion_steps: the steps of the object that Cycles samples
        most finely (every object is sampled at the same times in Umbra)."""
        r = self.scene.render
        curve = r.motion_blur_shutter_curve
        try:
            curve.initialize()
            ys = [curve.evaluate(curve.curves[0], i / 16) for i in range(17)]
            if max(ys) - min(ys) > 1e-4:
                self.warn("render", "the motion blur shutter curve is not flat; Umbra's shutter "
                          "is open evenly over its interval")
        except (AttributeError, IndexError, RuntimeError):
            pass
        c = getattr(self.scene, "cycles", None)
        if c is not None and getattr(c, "rolling_shutter_type", "NONE") != "NONE":
            self.warn("render", "rolling shutter is not supported; every row sees the whole "
                      "shutter")
        steps = [animation.object_motion_steps(o) for o in self.scene.objects]
        n = max([s for s in steps if s > 0] + [3])
        if n > 64:
            self.warn("render", "motion steps above 64 exported as 64")
            n = 64
        return n

    # ---- casters and catchers -------------------------------------------------------------
    def collection_members(self, name):
        coll = bpy.data.collections.get(name)
        return {o.name for o in coll.all_objects} if coll else set()

    def roles(self, objects):
        caster_src = self.collection_members(CASTERS_COLLECTION)
        catcher_src = self.collection_members(CATCHERS_COLLECTION)
        for o in self.scene.objects:
            if o.get("umbra_caster"):
                caster_src.add(o.name)
            if o.get("umbra_catcher"):
                catcher_src.add(o.name)
        casters, catchers = [], []
        for e in objects:
            src = self.source_of.get(e["name"])
            if src in caster_src:
                p = bpy.data.objects[src].get("umbra_skip_probability") if src in bpy.data.objects else None
                casters.append({"name": e["name"], "skip_probability": float(p)} if p else e["name"])
            elif src in catcher_src:
                catchers.append(e["name"])
        if casters and not catchers:
            # The default: every other surface catches, so "main + layer" removes the cast
            # shadows and keeps the casters as they look (docs/blender.md).
            catchers = [e["name"] for e in objects
                        if self.source_of.get(e["name"]) not in caster_src and "shape" in e
                        and e["name"] not in self.light_objects]
        return casters, catchers

    # ---- the shot -------------------------------------------------------------------------
    def export_frame(self, depsgraph):
        """Everything on the frame in hand, at the frame's own time."""
        from . import volumes
        self.materials = {}
        self.frame_meshes = {}
        self.step_data = {}
        groups = {}
        for inst in depsgraph.object_instances:
            obj = inst.object
            if inst.is_instance:
                parent = inst.parent.original.name if inst.parent is not None else ""
                groups.setdefault((parent, obj.original.name), (obj, []))[1].append(
                    inst.matrix_world.copy())
                continue
            if obj.original.hide_render:
                continue
            m = inst.matrix_world.copy()
            if obj.type == "LIGHT":
                self.light(obj, m)
            elif obj.type == "CAMERA":
                continue
            elif obj.type == "VOLUME" or volumes.fluid_domain(obj) is not None:
                volumes.export(self, obj, m)
            elif obj.type in ("MESH", "CURVE", "SURFACE", "META", "FONT"):
                for mod in getattr(obj, "modifiers", []):
                    if mod.type == "PARTICLE_SYSTEM" and mod.particle_system.settings.type == "HAIR":
                        self.warn(obj.original.name, "hair system '%s' is not supported; skipped"
                                  % mod.particle_system.name)
                self.mesh_object(obj, m)
            elif obj.type in ("EMPTY", "ARMATURE", "LIGHT_PROBE", "SPEAKER"):
                continue
            else:
                self.warn(obj.original.name, "object type %s is not supported; skipped" % obj.type)
        for (parent, _), (proto, mats) in groups.items():
            self.instances(parent, proto, mats)
        for key in self.objects:
            self.keys_of.setdefault(self.key_source(key), set()).add(key)
        for mname, m in self.materials.items():
            self.material_order.setdefault(mname, len(self.material_order))
            self.tracks.record(("material", mname), self.frame, m)
        # The evaluated world: its animated values (the original holds the file's).
        env = self.world(depsgraph.scene_eval.world)
        if env is not None:
            self.light_on_frame(("world",), env)
        cam = self.active_camera(self.frame)
        if cam is None:
            raise RuntimeError("the scene has no camera on frame %d" % self.frame)
        self.frame_camera = cam
        self.tracks.record((("camera",), "value"), self.frame, self.camera(depsgraph.objects[cam.name]))

    def key_source(self, key):
        return key[1]

    def run(self, depsgraph, frame_set):
        """The whole shot: `frame_set(frame, subframe)` re-evaluates `depsgraph` there."""
        from . import volumes
        self.has_media = False
        self.steps = self.motion_settings() if self.shutter else 0
        self.file_series = {}
        self.store = meshes.MeshFiles(self.assets)
        self.dirty = set()
        self.held = set()
        self.keys_of = {}
        self.placement = {}
        self.area_shapes = {}
        self.step_series = {}
        self.deforming = set()
        self.instance_keys = set()
        self.moving_instances = {}
        self.material_order = {}
        self.saved = {}
        self.frame_camera = None
        self.grid_keys = set()
        self.frame_warnings = {}  # (object, what with a %s for the frames) -> frames
        self.flagged = set()
        self.last_data = {}
        self.last_weld = {}  # object name -> its last frame's MeshData, whose weld may hold
        self.frame_cache = {}  # object name -> what its mesh_object recorded on the last frame
        self.moved = set()  # objects whose transform was evaluated since the last frame
        self.materials_changed = True
        self.step_data = {}

        def evaluate(t):
            # Which objects' geometry Blender evaluated again: only those are extracted again.
            f, s = animation.split_time(t)
            frame_set(f, s)
            updates = list(depsgraph.updates)
            self.flagged = {u.id.original.name for u in updates
                            if isinstance(u.id, bpy.types.Object) and u.is_updated_geometry}
            self.moved |= {u.id.original.name for u in updates
                           if isinstance(u.id, bpy.types.Object) and u.is_updated_transform}
            self.materials_changed = self.materials_changed or any(
                isinstance(u.id, (bpy.types.Material, bpy.types.NodeTree, bpy.types.Image))
                for u in updates)
            self.dirty |= self.flagged

        for frame in self.frame_list:
            self.frame, self.time = frame, float(frame)
            evaluate(frame)
            self.export_frame(depsgraph)
            # What moved or changed is known again from the next evaluation on.
            self.moved, self.materials_changed = set(), False
            if self.shutter:
                self.previous_step = {}
                for k, t in enumerate(animation.step_times(frame, self.shutter, self.steps)):
                    evaluate(t)
                    self.next_previous = {}
                    self.step_motion(depsgraph, k, t)
                    self.previous_step = self.next_previous
        self.has_media = any(k[0] == "medium" for k in self.objects)
        for (owner, what), frames in self.frame_warnings.items():
            self.warn(owner, what % frame_list_text(sorted(frames)))
        return self.document()
    # ---- the document ---------------------------------------------------------------------
    def held_samples(self, key, fields):
        """Cycles 3.4 does not blur lights: their values stay the frame's over its shutter."""
        if not self.shutter:
            return
        for field in fields:
            for t, v in list(self.tracks.samples.get((key, field), [])):
                if abs(t - round(t)) > 1e-9 or round(t) not in self.present.get(key, ()):
                    continue
                for s in animation.step_times(int(round(t)), self.shutter, self.steps):
                    if abs(s - t) > 1e-9:
                        self.tracks.record((key, field), s, v)

    def merged(self, key, owner, what):
        value, problem = self.tracks.value(key)
        if problem:
            self.warn(owner, "%s %s; the first frame's value is used" % (what, problem))
        return value

    def visibility(self, key):
        """None when `key` is on every frame, else its keyframed `visible`."""
        on = self.present.get(key, set())
        if all(f in on for f in self.frame_list):
            return None
        for f in self.frame_list:
            self.tracks.record((key, "visible"), f, f in on)
        return self.tracks.value((key, "visible"))[0]

    def document(self):
        objects = []
        for key, info in sorted(self.objects.items(), key=lambda kv: kv[1]["order"]):
            uname = info["name"]
            owner = self.source_of.get(uname, uname)
            if key in self.held:
                self.held_samples(key, ("transform",))
            e = {"name": uname}
            if key[0] == "medium":
                e["medium"] = self.merged((key, "medium"), owner, "a volume setting")
            else:
                if key[0] == "area":
                    e["shape"] = {"type": "mesh", "file": self.area_mesh(self.area_shapes[key])}
                    e["visible_to_camera"] = False
                else:
                    series = self.file_series[key]
                    e["shape"] = {"type": "mesh", "file": series.finish(self.frame_list)}
                    if key in self.deforming:
                        e["shape"]["motion_files"] = self.motion_files(key, series)
                e["material"] = self.merged((key, "material"), owner, "its material")
            if key in self.instance_keys:
                lst = self.file_series[key + ("list",)]
                e["instances"] = {"file": lst.finish(self.frame_list)}
                if self.shutter and lst.per_frame:
                    self.warn(owner, "instances move per frame but are not motion-blurred")
            else:
                e["transform"] = self.merged((key, "transform"), owner, "its transform")
            v = self.visibility(key)
            if v is not None:
                e["visible"] = v
            objects.append(e)
        lights = []
        for key, _ in sorted(self.lights.items(), key=lambda kv: kv[1]):
            fields = [f for (k, f) in self.tracks.samples if k == key and f != "visible"]
            self.held_samples(key, fields)
            entry = {f: self.merged((key, f), key[-1], "light setting '%s'" % f) for f in fields}
            if key == ("world",) and self.always_black(key):
                continue
            v = self.visibility(key)
            if v is not None:
                entry["visible"] = v
            lights.append(entry)
        materials = {m: self.merged(("material", m), m, "a material setting")
                     for m, _ in sorted(self.material_order.items(), key=lambda kv: kv[1])}
        casters, catchers = self.roles(objects)
        w, h = self.resolution()
        render = {"resolution": [w, h], "spp": self.samples(), "max_depth": self.max_depth(),
                  "frames": [self.first, self.last], "fps": round(self.fps, 6)}
        flt = self.pixel_filter()
        if flt:
            render["filter"] = flt
        if self.step > 1:
            render["frame_step"] = self.step
        if self.shutter:
            render["shutter"] = [round(self.shutter[0], 6), round(self.shutter[1], 6)]
            render["motion_steps"] = self.steps
        camera = self.merged((("camera",), "value"), "camera", "the camera")
        doc = {"render": render, "camera": camera, "materials": materials, "objects": objects,
               "lights": lights}
        if casters:
            doc["shadow_layers"] = {"casters": casters, "aovs": ["shadow_ratio"]}
            if catchers:
                doc["shadow_layers"]["catchers"] = catchers
        return doc

    def always_black(self, key):
        for (k, f), samples in self.tracks.samples.items():
            if k == key and f in ("radiance", "scale"):
                for _, v in samples:
                    if (max(v) if isinstance(v, list) else v) > 0:
                        return False
        return ("file" not in [f for (k, f) in self.tracks.samples if k == key]) or \
            all(v <= 0 for _, v in self.tracks.samples.get((key, "scale"), [(0, 1)]))

    def motion_files(self, key, series):
        """One file per motion step of every frame: the deformed mesh where it deforms, the
        frame's own mesh where it does not."""
        steps = self.step_series.get(key, {})
        names = []
        for k in range(self.steps):
            names.append(series.step_pattern(k))
        for f in self.frame_list:  # every frame rendered needs its files (assets)
            by_step = steps.get(f, {}) if f in self.present.get(key, ()) else {}
            for k in range(self.steps):
                digest, write = by_step.get(k, (None, None))
                if write is None:
                    series.link_step(f, k)
                else:
                    series.put_step(f, k, digest, write)
        return names

    def area_mesh(self, shape):
        """A unit square or disk (diameter 1) in the light's XY plane, facing its -Z, written once
        (Umbra's axes): the transform sizes and places it."""
        key = ("area-mesh", shape)
        if key in self.saved:
            return self.saved[key]
        os.makedirs(self.assets, exist_ok=True)
        path = os.path.join(self.assets, "umbra_area_%s.obj" % shape)
        if shape == "disk":
            n = 48
            pts = [(0.5 * math.cos(2 * math.pi * i / n), 0.5 * math.sin(2 * math.pi * i / n))
                   for i in range(n)]
        else:
            pts = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
        with open(path, "w") as f:
            f.write("v 0 0 0\n")
            for x, y in pts:
                f.write("v %.7g %.7g %.7g\n" % tuple(to_umbra((x, y, 0))))
            m = len(pts)
            # Counter-clockwise seen from -Z (local): the front faces down the light's axis.
            for i in range(m):
                a, b = i + 2, (i + 1) % m + 2
                f.write("f 1 %d %d\n" % (b, a))
        self.saved[key] = os.path.relpath(path, self.out_dir).replace(os.sep, "/")
        return self.saved[key]


def _write_bytes(path, data):
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


class FileSeries:
    """A file an entity needs on every frame: one file (assets/NAME.EXT) while its content stays
    the same, one per frame (assets/NAME.####.EXT) from the first frame it changes on; frames
    that repeat a file are hard links to it (MeshFiles)."""

    def __init__(self, name, ext, store):
        self.name, self.ext, self.store = name, ext, store
        self.first = None  # (digest, write) while nothing changed
        self.frames = []
        self.per_frame = False
        self.written = {}  # frame -> digest

    def _path(self, frame, step=None):
        tail = ".m%d" % step if step is not None else ""
        return "%s.%s%s.%s" % (self.name, frame_digits(4, frame), tail, self.ext)

    def put(self, frame, digest, write):
        if not self.per_frame:
            if self.first is None:
                self.first = (digest, write)
                self.frames = [frame]
                return
            if digest == self.first[0]:
                self.frames.append(frame)
                return
            self.per_frame = True
            for f in self.frames:
                self.store.put_file(self._path(f), self.first[0], self.first[1])
                self.written[f] = self.first[0]
            self.first = None
        self.store.put_file(self._path(frame), digest, write)
        self.written[frame] = digest

    def finish(self, frames):
        """The name the scene writes; every frame of `frames` gets a file (one it lacks, a
        frame the entity is hidden on, is linked to its nearest: the asset list wants every
        frame's file)."""
        if not self.per_frame:
            if self.first is not None:
                self.store.put_file("%s.%s" % (self.name, self.ext), self.first[0], self.first[1])
            return "assets/%s.%s" % (self.name, self.ext)
        have = sorted(self.written)
        for f in frames:
            if f not in self.written:
                near = min(have, key=lambda g: abs(g - f))
                self.store.link(self._path(near), self._path(f))
                self.written[f] = self.written[near]
        return "assets/%s.####.%s" % (self.name, self.ext)

    def step_pattern(self, k):
        return "assets/%s.####.m%d.%s" % (self.name, k, self.ext)

    def put_step(self, frame, k, digest, write):
        self.store.put_file(self._path(frame, k), digest, write)
        self.steps_written = getattr(self, "steps_written", set()) | {frame}

    def link_step(self, frame, k):
        src = self._path(frame) if self.per_frame else "%s.%s" % (self.name, self.ext)
        self.store.link(src, self._path(frame, k))


def _engine_class():
    """A render engine registered only while an export runs: Blender hands a render engine the
    depsgraph it renders with (render visibility, render modifier levels) and a frame_set that
    evaluates it at any frame and sub-frame, which is how Cycles samples its motion steps."""
    class UMBRA_RE_export(bpy.types.RenderEngine):
        bl_idname = "UMBRA_EXPORT"
        bl_label = "Umbra export"
        job = None

        def render(self, depsgraph):
            job = type(self).job
            if job is None or job.get("doc") is not None or job.get("error") is not None:
                return  # one view layer is enough: the shot is the same
            try:
                job["doc"] = job["exporter"].run(depsgraph, self.frame_set)
            except Exception as e:  # reported by export_scene
                import traceback
                job["error"] = e
                job["trace"] = traceback.format_exc()
    return UMBRA_RE_export


def export_scene(out_json, frames=None, scene=None):
    """Exports the current (or given) scene over `frames` (first, last; default the scene's
    range); returns the warning lines. The scene is evaluated through a render with a private
    engine (above); its settings, frame and compositor are left as they were."""
    import json
    scene = scene or bpy.context.scene
    ex = Exporter(scene, out_json, frames)
    engine = _engine_class()
    job = {"exporter": ex, "doc": None, "error": None}
    engine.job = job
    r = scene.render
    saved = (r.engine, r.use_compositing, r.use_sequencer, r.use_single_layer,
             scene.frame_current, scene.frame_subframe)
    bpy.utils.register_class(engine)
    try:
        r.engine = engine.bl_idname
        r.use_compositing = False
        r.use_sequencer = False
        r.use_single_layer = True
        bpy.ops.render.render(scene=scene.name)
    finally:
        r.engine, r.use_compositing, r.use_sequencer, r.use_single_layer = saved[:4]
        bpy.utils.unregister_class(engine)
        scene.frame_set(saved[4], subframe=saved[5])
    if job["error"] is not None:
        raise job["error"]
    if job["doc"] is None:
        raise RuntimeError("Blender did not evaluate the scene (does it have a camera?)")
    doc = job["doc"]
    os.makedirs(os.path.dirname(os.path.abspath(out_json)), exist_ok=True)
    tmp = out_json + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    os.replace(tmp, out_json)
    return ex.warnings
