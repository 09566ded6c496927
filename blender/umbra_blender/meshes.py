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

def _to_umbra(v):
    """Blender Z-up -> Umbra Y-up for rows of 3-vectors: (x, y, z) -> (x, z, -y)."""
    out = v[:, (0, 2, 1)]
    out[:, 2] *= -1
    return out


class MeshData:
    """The arrays of one evaluated mesh, by material slot: what a PLY file holds."""

    def __init__(self):
        self.slots = {}  # material index -> (positions, normals, uvs or None, indices)
        self.topology = None  # a digest of the polygons' loops: equal means the same topology
        # material index -> (vertex of each welded vertex, its first loop, the welded vertex of
        # each triangle corner): how a deformation step places its vertices as this frame's.
        self.corner_map = {}
        # material index -> (the welded vertex of every loop of the slot, -1 elsewhere; the
        # first loop of each welded vertex): the next frame's weld, when it still holds.
        self.loop_maps = {}
        self.counts = None  # (vertices, corners, polygons, triangles)
        self.wiring = None  # (topology digest, vertex of each corner, triangles' corners, materials)
        self.uv = None  # the UV of every corner, as read
        self._digests = {}

    def digest(self, slot):
        if slot not in self._digests:
            p, n, uv, idx = self.slots[slot]
            h = hashlib.blake2b(digest_size=16)
            for a in (p, n, idx) + ((uv,) if uv is not None else ()):
                h.update(a.tobytes())
            self._digests[slot] = h.hexdigest()
        return self._digests[slot]


def extract(obj_eval, weld_from=None, previous=None):
    """The evaluated object's mesh (modifiers applied, local space, Umbra axes), or None when it
    has no triangles. With `weld_from` (the MeshData of the same frame), only the vertices and
    normals are read and placed as they were there: a deformation step keeps the frame's
    triangles and its vertex order and count (Blender triangulates n-gons by their shape, so a
    deforming mesh's own triangles may flip from one time to the next; Cycles too keeps the
    frame's). Its `topology` then says whether the polygons are still the frame's. With
    `previous` (the same object's last extraction), its weld is kept where it still holds (the
    same polygons, and every welded vertex's corners still sharing a normal and a UV), which
    saves sorting the corners again on every frame of a deforming mesh.

    What a deforming mesh changes from frame to frame is its vertex positions and normals; its
    connectivity (which vertex each corner uses, the polygons, their materials and triangles)
    Blender's Python API hands out only slowly (foreach_get on loops and loop triangles is some
    8 ms for 20,000 triangles, 4x Blender's own evaluation of an armature on them). So the
    connectivity is read again only when the counts of vertices, corners, polygons or triangles
    change; a mesh that rewires itself with the same counts would keep its first wiring."""
    try:
        me = obj_eval.to_mesh()
    except RuntimeError:
        return None
    try:
        if me is None or len(me.polygons) == 0:
            return None
        if hasattr(me, "calc_normals_split"):
            me.calc_normals_split()
        me.calc_loop_triangles()
        nv, nl, npoly, nt = len(me.vertices), len(me.loops), len(me.polygons), len(me.loop_triangles)
        counts = (nv, nl, npoly, nt)
        co = np.empty(nv * 3, dtype=np.float32)
        me.vertices.foreach_get("co", co)
        co = _to_umbra(co.reshape(nv, 3))
        ln = np.empty(nl * 3, dtype=np.float32)
        me.loops.foreach_get("normal", ln)
        ln = _to_umbra(ln.reshape(nl, 3))
        known = next((d for d in (previous, weld_from) if d is not None and d.counts == counts),
                     None)
        if known is not None:
            wiring = known.wiring
        else:
            loop_vert = np.empty(nl, dtype=np.int32)
            me.loops.foreach_get("vertex_index", loop_vert)
            totals = np.empty(npoly, dtype=np.int32)
            me.polygons.foreach_get("loop_total", totals)
            poly_mat = np.empty(npoly, dtype=np.int32)
            me.polygons.foreach_get("material_index", poly_mat)
            loops = np.empty(nt * 3, dtype=np.int32)
            me.loop_triangles.foreach_get("loops", loops)
            mat = np.empty(nt, dtype=np.int32)
            me.loop_triangles.foreach_get("material_index", mat)
            topology = hashlib.blake2b(loop_vert.tobytes() + totals.tobytes() +
                                       poly_mat.tobytes(), digest_size=16).hexdigest()
            wiring = (topology, loop_vert, loops, mat)
        topology, loop_vert, loops, mat = wiring
        uv = None
        if weld_from is None and me.uv_layers.active is not None:
            uv = np.empty(nl * 2, dtype=np.float32)
            me.uv_layers.active.data.foreach_get("uv", uv)
            uv = uv.reshape(nl, 2)
    finally:
        obj_eval.to_mesh_clear()
    data = MeshData()
    data.topology = topology
    data.counts = counts
    data.wiring = wiring
    data.uv = uv
    if weld_from is not None:
        if topology != weld_from.topology:
            return data  # no slots: the caller keeps the frame's mesh
        for slot, (verts, first_loop, inverse) in weld_from.corner_map.items():
            _, _, uv, idx = weld_from.slots[slot]
            data.corner_map[slot] = weld_from.corner_map[slot]
            data.slots[slot] = (co[verts], ln[first_loop], uv, idx)
        return data
    tri_loops = loops.reshape(nt, 3)
    reuse = previous is not None and previous.topology == topology
    slots = np.unique(mat)
    for slot in slots:
        # The slot's triangle corners (all of them for a one-material mesh, without a copy).
        corners = loops if len(slots) == 1 else tri_loops[mat == slot].reshape(-1)
        inverse = None
        if reuse and int(slot) in previous.loop_maps:
            loop_map, first_loop, slot_loops = previous.loop_maps[int(slot)]
            # The weld holds if each of the slot's corners (loops) still has its welded vertex's
            # normal and UV (UVs that did not change at all still do).
            whole = len(slot_loops) == nl
            of = loop_map if whole else loop_map[slot_loops]
            if (np.array_equal(ln if whole else ln[slot_loops], ln[first_loop[of]]) and
                    (uv is None or (previous.uv is not None and np.array_equal(uv, previous.uv))
                     or np.array_equal(uv if whole else uv[slot_loops], uv[first_loop[of]]))):
                inverse = loop_map[corners]
        if inverse is None:
            # One welded vertex per distinct (vertex, normal, uv) among the slot's corners.
            key = np.zeros(len(corners), dtype=[("v", "<i4"), ("n", "<f4", 3), ("t", "<f4", 2)])
            key["v"] = loop_vert[corners]
            key["n"] = ln[corners]
            if uv is not None:
                key["t"] = uv[corners]
            _, first, inverse = np.unique(key.view(np.dtype((np.void, key.dtype.itemsize))),
                                          return_index=True, return_inverse=True)
            first_loop = corners[first]
            inverse = inverse.reshape(-1).astype(np.int32)
            loop_map = np.full(nl, -1, dtype=np.int32)
            loop_map[corners] = inverse
            slot_loops = np.flatnonzero(loop_map >= 0)
        verts = loop_vert[first_loop]
        data.loop_maps[int(slot)] = (loop_map, first_loop, slot_loops)
        data.corner_map[int(slot)] = (verts, first_loop, inverse)
        data.slots[int(slot)] = (co[verts], ln[first_loop],
                                 uv[first_loop] if uv is not None else None,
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
