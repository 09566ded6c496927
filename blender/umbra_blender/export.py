"""Blender scene -> Umbra scene JSON and an assets folder.

The one place where Blender's conventions become Umbra's:
  * axes: Blender is Z-up, Umbra Y-up; a point (x, y, z) becomes (x, z, -y) (`to_umbra`), once,
    here, for every position, direction and transform written;
  * units: light powers are converted so that Umbra matches Cycles' brightness (factors below,
    each from Cycles 3.4's light code, and checked by tests/blender/test_cycles_match.py);
  * the camera's sensor fit becomes Umbra's vertical field of view.

Anything that cannot be exported is reported as one warning line per object naming what was
skipped; nothing is dropped silently.
"""

import math
import os
import shutil

import bpy
import mathutils

CASTERS_COLLECTION = "Umbra Casters"
CATCHERS_COLLECTION = "Umbra Catchers"

# Blender Z-up -> Umbra Y-up: x stays, Blender's up (z) becomes y, Blender's forward (y) is -z.
AXES = mathutils.Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))


def to_umbra(v):
    """A Blender point or direction (3-vector) in Umbra's axes."""
    return [v[0], v[2], -v[1]]


def matrix_to_umbra(m):
    """A Blender object-to-world matrix as an Umbra object-to-world matrix (Umbra's axes on both
    sides: the object's local axes are converted too, so local geometry written in Umbra's axes
    lands where Blender shows it)."""
    return AXES @ m @ AXES.inverted()


def rows(m):
    return [[round(m[r][c], 9) for c in range(4)] for r in range(4)]


class Exporter:
    def __init__(self, scene, depsgraph, out_json, frames=None):
        self.scene = scene
        self.depsgraph = depsgraph
        self.out_json = os.path.abspath(out_json)
        self.out_dir = os.path.dirname(self.out_json)
        self.assets = os.path.join(self.out_dir, "assets")
        self.frames = frames
        self.warnings = []
        self.materials = {}
        self.objects = []
        self.lights = []
        self.copied = {}
        self.written = set()  # absolute paths of the files this export wrote
        self.names = set()

    # ---- messages -------------------------------------------------------------------------
    def warn(self, obj_name, what):
        line = "%s: %s" % (obj_name, what)
        if line not in self.warnings:
            self.warnings.append(line)

    def unique(self, name):
        base = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name) or "object"
        n, i = base, 1
        while n in self.names:
            i += 1
            n = "%s.%d" % (base, i)
        self.names.add(n)
        return n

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
        os.makedirs(self.assets, exist_ok=True)
        dest = os.path.join(self.assets, self.unique(image.name) + ".png")
        try:
            image.save_render(dest, scene=self.scene)
        except RuntimeError as e:
            self.warn(owner, "image '%s' could not be saved (%s); skipped" % (image.name, e))
            return None
        return os.path.relpath(dest, self.out_dir).replace(os.sep, "/")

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
        if key in self.materials:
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
        return "mat_" + "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in material.name)

    # ---- meshes ---------------------------------------------------------------------------
    def write_obj(self, name, mesh, matrix, tris):
        """Writes the triangles `tris` of an evaluated mesh as OBJ in world space (Umbra axes)."""
        os.makedirs(self.assets, exist_ok=True)
        path = os.path.join(self.assets, name + ".obj")
        normal_m = matrix.to_3x3().inverted_safe().transposed()
        uv = mesh.uv_layers.active.data if mesh.uv_layers.active else None
        loops = mesh.loops
        with open(path, "w") as f:
            f.write("# exported by the Umbra add-on from Blender %s\n" % bpy.app.version_string)
            vi = {}
            for t in tris:
                for li, v in zip(t.loops, t.vertices):
                    if v not in vi:
                        vi[v] = len(vi) + 1
                        p = matrix @ mesh.vertices[v].co
                        f.write("v %.7g %.7g %.7g\n" % tuple(to_umbra(p)))
            for t in tris:
                for li in t.loops:
                    n = (normal_m @ loops[li].normal).normalized()
                    f.write("vn %.6g %.6g %.6g\n" % tuple(to_umbra(n)))
                    if uv is not None:
                        f.write("vt %.7g %.7g\n" % tuple(uv[li].uv))
            k = 0
            for t in tris:
                corners = []
                for v in t.vertices:
                    k += 1
                    corners.append("%d/%s/%d" % (vi[v], str(k) if uv is not None else "", k))
                f.write("f %s\n" % " ".join(corners))
        return os.path.relpath(path, self.out_dir).replace(os.sep, "/")

    def mesh_object(self, obj, matrix):
        try:
            mesh = obj.to_mesh()
        except RuntimeError:
            mesh = None
        if mesh is None or len(mesh.polygons) == 0:
            self.warn(obj.name, "%s object without a mesh result; skipped" % obj.type)
            if mesh is not None:
                obj.to_mesh_clear()
            return
        if hasattr(mesh, "calc_normals_split"):
            mesh.calc_normals_split()
        mesh.calc_loop_triangles()
        by_material = {}
        for t in mesh.loop_triangles:
            by_material.setdefault(t.material_index, []).append(t)
        for index, tris in sorted(by_material.items()):
            material = None
            if index < len(obj.material_slots):
                material = obj.material_slots[index].material
            mname = self.material(material, obj.name)
            name = self.unique(obj.name if len(by_material) == 1 else "%s.%s" % (obj.name, mname))
            f = self.write_obj(name, mesh, matrix, tris)
            self.objects.append({"name": name, "shape": {"type": "mesh", "file": f},
                                 "material": mname, "_source": obj.name})
        obj.to_mesh_clear()

    # ---- lights ---------------------------------------------------------------------------
    def light(self, obj, matrix):
        light = obj.data
        c = light.color
        name = self.unique(obj.name)
        pos = to_umbra(matrix.to_translation())
        axis = (matrix.to_3x3() @ mathutils.Vector((0, 0, -1))).normalized()
        if light.type in ("POINT", "SPOT"):
            # Cycles 3.4: radiance P C / (4 pi * pi r^2) over a disk of radius r facing the
            # shading point, i.e. intensity P C / (4 pi) whatever r.
            k = light.energy / (4 * math.pi)
            entry = {"name": name, "position": pos, "intensity": [c[0] * k, c[1] * k, c[2] * k]}
            if light.shadow_soft_size > 0:
                self.warn(obj.name, "light radius %.3g exported as a point (sharp shadows)"
                          % light.shadow_soft_size)
            if light.type == "POINT":
                entry["type"] = "point"
            else:
                entry["type"] = "spot"
                entry["target"] = [pos[i] + v for i, v in enumerate(to_umbra(axis))]
                # Blender's spot: cone of full angle spot_size, blend as Cycles 3.4 computes it.
                entry["cone_angle"] = round(math.degrees(light.spot_size) / 2, 6)
                entry["blender_blend"] = round(light.spot_blend, 6)
            self.lights.append(entry)
        elif light.type == "SUN":
            entry = {"name": name, "type": "directional", "direction": to_umbra(axis),
                     "irradiance": [c[0] * light.energy, c[1] * light.energy, c[2] * light.energy]}
            if light.angle > 0:
                entry["angle"] = round(math.degrees(light.angle), 6)
            self.lights.append(entry)
        elif light.type == "AREA":
            # A one-sided emitter facing the light's -Z, of radiance P C / (4 A) (Cycles 3.4), A
            # its world-space area (the object's scale counts).
            sx = light.size
            sy = light.size_y if light.shape in ("RECTANGLE", "ELLIPSE") else light.size
            ax = matrix.to_3x3() @ mathutils.Vector((sx, 0, 0))
            ay = matrix.to_3x3() @ mathutils.Vector((0, sy, 0))
            area = ax.length * ay.length * (math.pi / 4 if light.shape in ("DISK", "ELLIPSE") else 1)
            if area <= 0:
                self.warn(obj.name, "area light of zero size; skipped")
                return
            k = light.energy / (4 * area)
            if light.spread < math.pi - 1e-4:
                self.warn(obj.name, "area light spread %.1f deg exported as 180"
                          % math.degrees(light.spread))
            f = self.write_area_mesh(name, matrix, sx, sy, light.shape in ("DISK", "ELLIPSE"))
            mname = "light_" + name
            self.materials[mname] = {"type": "emission",
                                     "radiance": [c[0] * k, c[1] * k, c[2] * k]}
            # Cycles' lights are invisible to camera rays.
            self.objects.append({"name": name, "shape": {"type": "mesh", "file": f},
                                 "material": mname, "visible_to_camera": False,
                                 "_source": obj.name, "_light": True})
        else:
            self.warn(obj.name, "light type %s is not supported; skipped" % light.type)

    def write_area_mesh(self, name, matrix, sx, sy, round_shape):
        """The light's emitting shape in world space, wound to face the light's -Z."""
        os.makedirs(self.assets, exist_ok=True)
        path = os.path.join(self.assets, name + ".obj")
        if round_shape:
            n = 48
            pts = [(0.5 * sx * math.cos(2 * math.pi * i / n), 0.5 * sy * math.sin(2 * math.pi * i / n))
                   for i in range(n)]
        else:
            pts = [(-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2)]
        with open(path, "w") as f:
            f.write("v %.7g %.7g %.7g\n" % tuple(to_umbra(matrix @ mathutils.Vector((0, 0, 0)))))
            for x, y in pts:
                f.write("v %.7g %.7g %.7g\n" % tuple(to_umbra(matrix @ mathutils.Vector((x, y, 0)))))
            m = len(pts)
            # Counter-clockwise seen from -Z (local): the front faces down the light's axis.
            for i in range(m):
                a, b = i + 2, (i + 1) % m + 2
                f.write("f 1 %d %d\n" % (b, a))
        return os.path.relpath(path, self.out_dir).replace(os.sep, "/")

    # ---- world ----------------------------------------------------------------------------
    def world(self):
        world = self.scene.world
        if world is None:
            return
        if not world.use_nodes or world.node_tree is None:
            c = world.color
            self.lights.append({"name": "world", "type": "environment", "radiance": [c[0], c[1], c[2]]})
            return
        out = None
        for n in world.node_tree.nodes:
            if n.type == "OUTPUT_WORLD" and (n.is_active_output or out is None):
                out = n
        if out is None or not out.inputs["Surface"].is_linked:
            return
        bg = out.inputs["Surface"].links[0].from_node
        if bg.type != "BACKGROUND":
            self.warn("World", "surface node %s is not supported; no environment" % bg.bl_idname)
            return
        strength = bg.inputs["Strength"].default_value
        col = bg.inputs["Color"]
        if not col.is_linked:
            c = col.default_value
            if strength * max(c[0], c[1], c[2]) > 0:
                self.lights.append({"name": "world", "type": "environment",
                                    "radiance": [c[0] * strength, c[1] * strength, c[2] * strength]})
            return
        env = col.links[0].from_node
        if env.type != "TEX_ENVIRONMENT" or env.image is None:
            self.warn("World", "colour driven by %s; exported as its unlinked value" % env.bl_idname)
            c = col.default_value
            self.lights.append({"name": "world", "type": "environment",
                                "radiance": [c[0] * strength, c[1] * strength, c[2] * strength]})
            return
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
            return
        # Blender's equirectangular image centre looks along +X (Z-up) and Umbra's along +Z
        # (Y-up): a quarter turn about Umbra's +Y, then the mapping's turn about Blender's +Z
        # (Umbra's +Y). The sign: Mapping rotates the lookup vector, the inverse of the image.
        self.lights.append({"name": "world", "type": "environment", "file": f,
                            "scale": strength,
                            "transform": {"rotate": {"axis": [0, 1, 0], "angle": 90 + rotation}}})

    def environment_exr(self, image):
        path = bpy.path.abspath(image.filepath, library=image.library) if image.filepath else ""
        if path.lower().endswith(".exr") and os.path.isfile(path) and not image.packed_file:
            return self.asset(path)
        os.makedirs(self.assets, exist_ok=True)
        dest = os.path.join(self.assets, self.unique(image.name) + ".exr")
        s = self.scene.render.image_settings
        old = (s.file_format, s.color_depth)
        try:
            s.file_format = "OPEN_EXR"
            s.color_depth = "32"
            image.save_render(dest, scene=self.scene)
        except RuntimeError as e:
            self.warn("World", "environment image '%s' could not be converted (%s)" % (image.name, e))
            return None
        finally:
            s.file_format, s.color_depth = old
        return os.path.relpath(dest, self.out_dir).replace(os.sep, "/")

    # ---- camera and render ----------------------------------------------------------------
    def camera(self):
        cam = self.scene.camera
        if cam is None:
            raise RuntimeError("the scene has no camera")
        m = cam.matrix_world.normalized()
        eye = m.to_translation()
        forward = (m.to_3x3() @ mathutils.Vector((0, 0, -1))).normalized()
        up = (m.to_3x3() @ mathutils.Vector((0, 1, 0))).normalized()
        d = cam.data
        if d.type != "PERSP":
            self.warn(cam.name, "camera type %s exported as perspective" % d.type)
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
            self.warn(cam.name, "lens shift is not supported; exported centred")
        if d.dof.use_dof:
            dist = d.dof.focus_distance
            if d.dof.focus_object is not None:
                dist = abs(forward.dot(d.dof.focus_object.matrix_world.to_translation() - eye))
            c["lens_radius"] = d.lens * 1e-3 / (2 * max(d.dof.aperture_fstop, 1e-5))
            c["focus_distance"] = max(dist, 1e-6)
        return c

    def max_depth(self):
        """Cycles counts bounces after the first hit (0 = direct light only), Umbra scattering
        events (1 = direct light only): max_depth = max_bounces + 1. Cycles' per-kind limits
        (diffuse, glossy, transmission, volume) have no Umbra equivalent; a volume limit below
        the total is reported, since Cycles' default of 0 makes its smoke single-scattering."""
        if self.scene.render.engine != "CYCLES":
            return 8
        c = self.scene.cycles
        if any(m.get("medium") for m in self.objects) and c.volume_bounces < c.max_bounces:
            self.warn("render", "Cycles volume bounces (%d) below max bounces (%d): Umbra's "
                      "smoke scatters up to %d times, as every other path"
                      % (c.volume_bounces, c.max_bounces, c.max_bounces + 1))
        return int(c.max_bounces) + 1

    def resolution(self):
        r = self.scene.render
        return (max(1, r.resolution_x * r.resolution_percentage // 100),
                max(1, r.resolution_y * r.resolution_percentage // 100))

    def samples(self):
        if self.scene.render.engine == "CYCLES":
            return int(self.scene.cycles.samples)
        return 64

    # ---- casters and catchers -------------------------------------------------------------
    def collection_members(self, name):
        coll = bpy.data.collections.get(name)
        return {o.name for o in coll.all_objects} if coll else set()

    def roles(self):
        caster_src = self.collection_members(CASTERS_COLLECTION)
        catcher_src = self.collection_members(CATCHERS_COLLECTION)
        for o in self.scene.objects:
            if o.get("umbra_caster"):
                caster_src.add(o.name)
            if o.get("umbra_catcher"):
                catcher_src.add(o.name)
        casters, catchers = [], []
        for e in self.objects:
            src = e.get("_source")
            if src in caster_src:
                p = bpy.data.objects[src].get("umbra_skip_probability") if src in bpy.data.objects else None
                casters.append({"name": e["name"], "skip_probability": float(p)} if p else e["name"])
            elif src in catcher_src:
                catchers.append(e["name"])
        if casters and not catchers:
            # The default: every other surface catches, so "main + layer" removes the cast
            # shadows and keeps the casters as they look (docs/blender.md).
            catchers = [e["name"] for e in self.objects
                        if e.get("_source") not in caster_src and "shape" in e and not e.get("_light")]
        return casters, catchers

    # ---- the whole scene ------------------------------------------------------------------
    def run(self):
        from . import volumes
        for inst in self.depsgraph.object_instances:
            obj = inst.object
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
                        self.warn(obj.name, "hair system '%s' is not supported; skipped"
                                  % mod.particle_system.name)
                self.mesh_object(obj, m)
            elif obj.type in ("EMPTY", "ARMATURE", "LIGHT_PROBE", "SPEAKER"):
                continue
            else:
                self.warn(obj.name, "object type %s is not supported; skipped" % obj.type)
        self.world()
        casters, catchers = self.roles()
        w, h = self.resolution()
        frames = self.frames or (self.scene.frame_start, self.scene.frame_end)
        doc = {
            "render": {"resolution": [w, h], "spp": self.samples(),
                       "max_depth": self.max_depth(),
                       "frames": [int(frames[0]), int(frames[1])]},
            "camera": self.camera(),
            "materials": self.materials,
            "objects": [{k: v for k, v in e.items() if not k.startswith("_")} for e in self.objects],
            "lights": self.lights,
        }
        if casters:
            doc["shadow_layers"] = {"casters": casters, "aovs": ["shadow_ratio"]}
            if catchers:
                doc["shadow_layers"]["catchers"] = catchers
        return doc


def export_scene(out_json, frames=None, scene=None):
    """Exports the current (or given) scene; returns the warning lines."""
    import json
    scene = scene or bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ex = Exporter(scene, depsgraph, out_json, frames)
    doc = ex.run()
    os.makedirs(os.path.dirname(os.path.abspath(out_json)), exist_ok=True)
    tmp = out_json + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    os.replace(tmp, out_json)
    return ex.warnings
