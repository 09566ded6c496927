#pragma once
// Triangle meshes in world space, and the built-in shapes. Meshes are transformed once at load so
// that hit points, normals and light sampling all work in one space.
#include <cstdint>
#include <string>
#include <vector>

#include "core/math/transform.h"

namespace umbra {

struct TriangleMesh {
    std::vector<Vec3> positions;
    std::vector<Vec3> normals; // per vertex, optional (empty: flat shading)
    std::vector<uint32_t> indices;
    // Texture coordinates per triangle corner (3 per triangle, so seams need no split
    // vertices), optional. v grows upwards, as in Blender and OpenGL.
    std::vector<Vec2> uvs;
    // Deformation within the shutter (a `motion_files` mesh): the vertices, and the normals
    // when the mesh has them, at each motion step in world space, with the topology above.
    // Between two steps every vertex moves linearly, as Embree interpolates its time steps, so
    // what rays meet, what is shaded and what light sampling picks agree exactly. Empty: the
    // mesh does not deform (it may still move rigidly by its object's Motion).
    std::vector<std::vector<Vec3>> step_positions, step_normals;
    bool deforms() const { return !step_positions.empty(); }
    // Vertex v (and its normal, not unit) at shutter position u.
    Vec3 position_at(uint32_t v, float u) const;
    Vec3 normal_at(uint32_t v, float u) const;
    size_t triangle_count() const { return indices.size() / 3; }
    bool has_uvs() const { return !uvs.empty(); }
    // Sets `uvs` from one coordinate per vertex.
    void set_vertex_uvs(const std::vector<Vec2>& per_vertex);
    void transform(const Transform& t);
    float triangle_area(size_t tri) const;
    float area() const;
};

// Unit shapes in object space: the quad is [-1,1]^2 in the XY plane facing +Z, the box is
// [-1,1]^3 with outward faces. Their texture coordinates (docs/scene-format.md): the quad maps
// (x, y) = (-1, -1)..(1, 1) to (u, v) = (0, 0)..(1, 1); each box face gets the whole [0, 1]^2,
// upright when seen from outside (for the top and bottom faces, u follows +X).
TriangleMesh make_quad();
TriangleMesh make_box();

// Loads OBJ (tinyobjloader) or PLY by extension. Throws std::runtime_error with a message that
// names the file and the problem.
// The format is taken from `name`'s extension (the file's name as the scene gives it; a farm
// asset's path is a blob without one), or from the path's when `name` is empty.
TriangleMesh load_mesh_file(const std::string& path, const std::string& name = "");

struct Sphere {
    Vec3 center;
    float radius = 1;
    // The object's axes in world space (unit): texture coordinates turn with the sphere.
    Vec3 axis_x{1, 0, 0}, axis_y{0, 1, 0}, axis_z{0, 0, 1};
};

// A sphere's texture coordinates at unit direction `d` from its centre (world space):
// longitude u = atan2(-z, x) / 2 pi in [0, 1), counter-clockwise seen from above, starting at
// the object's +X; latitude v = 0 at the -Y pole, 1 at the +Y pole.
Vec2 sphere_uv(const Sphere& s, const Vec3& d);

} // namespace umbra
