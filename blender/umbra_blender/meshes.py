"""Evaluated meshes -> binary PLY files, once per distinct shape.

A mesh is written in its object's local space (Umbra's axes), so an object that only moves is
written once and placed by its keyframed transform; a mesh that deforms gets one file per frame
(`NAME.####.ply`, hard links where a frame repeats an earlier one) and, with motion blur, one
per motion step (`NAME.####.mK.ply`, the scene format's `motion_files`).

Corners are welded where they share a vertex, a normal and a texture coordinate, so hard edges
(split normals, flat faces) keep their own normals and smooth surfaces share theirs. All the
arrays go through numpy: a frame of a character-sized mesh takes milliseconds, beside Blender's
own evaluation of it.
"""

import hashlib
import os
import shutil

import numpy as np

# Blender Z-up -> Umbra Y-up for rows of 3-vectors: (x, y, z) -> (x, z, -y).
_AXES = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], dtype=np.float32)


def _to_umbra(v):
    return v @ _AXES


class MeshData:
    """The arrays of one evaluated mesh, by material slot: what a PLY file holds."""

    def __init__(self):
        self.slots = {}  # material index -> (positions, normals, uvs or None, indices)
        self.topology = None  # a digest of the triangles' corners: equal means same topology
        self.corner_map = {}  # material index -> (vertex of each welded vertex, loop of it)

    def digest(self, slot):
        p, n, uv, idx = self.slots[slot]
        h = hashlib.blake2b(digest_size=16)
        for a in (p, n, idx) + ((uv,) if uv is not None else ()):
            h.update(a.tobytes())
        return h.hexdigest()


def extract(obj_eval, weld_from=None):
    """The evaluated object's mesh (modifiers applied, local space, Umbra axes), or None when it
    has no triangles. With `weld_from` (the MeshData of the same frame), only the vertices and
    normals are read and placed as they were there: a deformation step keeps the frame's
    triangles and its vertex order and count (Blender triangulates quads by their shape, so a
    deforming mesh's own triangles may flip from one time to the next; Cycles too keeps the
    frame's). Its `topology` then says whether the polygons are still the frame's."""
    try:
        me = obj_eval.to_mesh()
    except RuntimeError:
        return None
    try:
        if me is None or len(me.polygons) == 0:
            return None
        if hasattr(me, "calc_normals_split"):
            me.calc_normals_split()
        nv, nl, npoly = len(me.vertices), len(me.loops), len(me.polygons)
        co = np.empty(nv * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        co = _to_umbra(co.reshape(nv, 3))
        loop_vert = np.empty(nl, dtype=np.int32)
        me.loops.foreach_get("vertex_index", loop_vert)
        ln = np.empty(nl * 3, dtype=np.float32)
        me.loops.foreach_get("normal", ln)
        ln = _to_umbra(ln.reshape(nl, 3))
        totals = np.empty(npoly, dtype=np.int32)
        me.polygons.foreach_get("loop_total", totals)
        poly_mat = np.empty(npoly, dtype=np.int32)
        me.polygons.foreach_get("material_index", poly_mat)
        topology = hashlib.blake2b(loop_vert.tobytes() + totals.tobytes() + poly_mat.tobytes(),
                                   digest_size=16).hexdigest()
        if weld_from is None:
            me.calc_loop_triangles()
            nt = len(me.loop_triangles)
            loops = np.empty(nt * 3, dtype=np.int32)
            me.loop_triangles.foreach_get("loops", loops)
            mat = np.empty(nt, dtype=np.int32)
            me.loop_triangles.foreach_get("material_index", mat)
            uv = None
            if me.uv_layers.active is not None:
                uv = np.empty(nl * 2, dtype=np.float32)
                me.uv_layers.active.data.foreach_get("uv", uv)
                uv = uv.reshape(nl, 2)
    finally:
        obj_eval.to_mesh_clear()
    data = MeshData()
    data.topology = topology
    if weld_from is not None:
        if topology != weld_from.topology:
            return data  # no slots: the caller keeps the frame's mesh
        for slot, (verts, first_loop, inverse) in weld_from.corner_map.items():
            _, _, uv, idx = weld_from.slots[slot]
            data.corner_map[slot] = weld_from.corner_map[slot]
            data.slots[slot] = (np.ascontiguousarray(co[verts]),
                                np.ascontiguousarray(ln[first_loop]), uv, idx)
        return data
    tri_loops = loops.reshape(nt, 3)
    for slot in np.unique(mat):
        corners = tri_loops[mat == slot].reshape(-1)
        # One welded vertex per distinct (vertex, normal, uv) among the slot's corners.
        key = np.zeros(len(corners), dtype=[("v", "<i4"), ("n", "<f4", 3), ("t", "<f4", 2)])
        key["v"] = loop_vert[corners]
        key["n"] = ln[corners]
        if uv is not None:
            key["t"] = uv[corners]
        _, first, inverse = np.unique(key.view(np.dtype((np.void, key.dtype.itemsize))),
                                      return_index=True, return_inverse=True)
        first_loop = corners[first]
        verts = loop_vert[first_loop]
        inverse = inverse.reshape(-1).astype(np.int32)
        data.corner_map[int(slot)] = (verts, first_loop, inverse)
        data.slots[int(slot)] = (np.ascontiguousarray(co[verts]),
                                 np.ascontiguousarray(ln[first_loop]),
                                 np.ascontiguousarray(uv[first_loop]) if uv is not None else None,
                                 inverse.reshape(-1, 3))
    return data


def write_ply(path, positions, normals, uvs, indices):
    """A binary little-endian PLY (what core/geometry/ply_reader.cpp reads): x y z nx ny nz
    [u v] per vertex, triangles as uchar-counted int lists. Written beside and renamed, so a
    reader never sees half a file."""
    n = len(positions)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"),
              ("nz", "<f4")]
    if uvs is not None:
        fields += [("u", "<f4"), ("v", "<f4")]
    vert = np.empty(n, dtype=fields)
    vert["x"], vert["y"], vert["z"] = positions[:, 0], positions[:, 1], positions[:, 2]
    vert["nx"], vert["ny"], vert["nz"] = normals[:, 0], normals[:, 1], normals[:, 2]
    if uvs is not None:
        vert["u"], vert["v"] = uvs[:, 0], uvs[:, 1]
    face = np.empty(len(indices), dtype=[("n", "u1"), ("i", "<i4", 3)])
    face["n"] = 3
    face["i"] = indices
    header = ["ply", "format binary_little_endian 1.0", "comment exported by the Umbra add-on",
              "element vertex %d" % n]
    header += ["property float %s" % f for f, _ in fields]
    header += ["element face %d" % len(indices), "property list uchar int vertex_indices",
               "end_header"]
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(vert.tobytes())
        f.write(face.tobytes())
    os.replace(tmp, path)


def writer(data, slot):
    """A function that writes slot `slot` of `data` as a PLY at the path it is given."""
    p, n, uv, idx = data.slots[slot]
    return lambda path: write_ply(path, p, n, uv, idx)


class MeshFiles:
    """The assets folder's generated files: each content (by digest) written once, and linked
    (hard links, else copies) under every other name that needs the same bytes."""

    def __init__(self, folder):
        self.folder = folder
        self.by_digest = {}  # digest -> absolute path written
        self.bytes_written = 0
        self.files = 0

    def put_file(self, name, digest, write):
        os.makedirs(self.folder, exist_ok=True)
        dest = os.path.join(self.folder, name)
        src = self.by_digest.get(digest)
        if src is not None:
            self._link(src, dest)
            return
        write(dest)
        self.bytes_written += os.path.getsize(dest)
        self.files += 1
        self.by_digest[digest] = dest

    def link(self, src_name, dst_name):
        self._link(os.path.join(self.folder, src_name), os.path.join(self.folder, dst_name))

    @staticmethod
    def _link(src, dest):
        if os.path.abspath(src) == os.path.abspath(dest):
            return
        try:
            if os.path.lexists(dest):
                if os.path.exists(dest) and os.path.samefile(src, dest):
                    return
                os.remove(dest)
            os.link(src, dest)
        except OSError:
            shutil.copyfile(src, dest)
