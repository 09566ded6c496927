#include "core/geometry/mesh.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <tiny_obj_loader.h>

#include "core/geometry/ply_reader.h"
#include "core/math/motion.h"

namespace umbra {

void TriangleMesh::transform(const Transform& t) {
    for (Vec3& p : positions) p = t.point(p);
    for (Vec3& n : normals) n = normalize(t.normal(n));
}

Vec3 TriangleMesh::position_at(uint32_t v, float u) const {
    size_t i;
    float f;
    motion_segment(u, step_positions.size(), &i, &f);
    return step_positions[i][v] * (1 - f) + step_positions[i + 1][v] * f;
}

Vec3 TriangleMesh::normal_at(uint32_t v, float u) const {
    if (step_normals.empty()) return normals[v];
    size_t i;
    float f;
    motion_segment(u, step_normals.size(), &i, &f);
    return step_normals[i][v] * (1 - f) + step_normals[i + 1][v] * f;
}

float TriangleMesh::triangle_area(size_t tri) const {
    const Vec3& a = positions[indices[3 * tri]];
    const Vec3& b = positions[indices[3 * tri + 1]];
    const Vec3& c = positions[indices[3 * tri + 2]];
    return 0.5f * length(cross(b - a, c - a));
}

float TriangleMesh::area() const {
    double s = 0;
    for (size_t i = 0; i < triangle_count(); ++i) s += triangle_area(i);
    return static_cast<float>(s);
}

void TriangleMesh::set_vertex_uvs(const std::vector<Vec2>& per_vertex) {
    uvs.resize(indices.size());
    for (size_t i = 0; i < indices.size(); ++i) uvs[i] = per_vertex[indices[i]];
}

Vec2 sphere_uv(const Sphere& s, const Vec3& d) {
    constexpr float kInv2Pi = 0.15915494309189535f, kInvPi = 0.3183098861837907f;
    const float x = dot(d, s.axis_x), y = dot(d, s.axis_y), z = dot(d, s.axis_z);
    float u = std::atan2(-z, x) * kInv2Pi;
    if (u < 0) u += 1;
    const float v = 0.5f + std::asin(std::clamp(y, -1.0f, 1.0f)) * kInvPi;
    return {u, v};
}

TriangleMesh make_quad() {
    TriangleMesh m;
    m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
    m.indices = {0, 1, 2, 0, 2, 3};
    m.set_vertex_uvs({{0, 0}, {1, 0}, {1, 1}, {0, 1}});
    return m;
}

TriangleMesh make_box() {
    TriangleMesh m;
    // Each face has its own four vertices so flat normals stay exact.
    const Vec3 n[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const Vec3& f : n) {
        // u x v = f, so the corners below wind counter-clockwise seen from outside.
        const Vec3 u = std::fabs(f.x) > 0.5f ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
        const Vec3 v = cross(f, u);
        const uint32_t base = static_cast<uint32_t>(m.positions.size());
        m.positions.push_back(f - u - v);
        m.positions.push_back(f + u - v);
        m.positions.push_back(f + u + v);
        m.positions.push_back(f - u + v);
        m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
    // Corner k of each face is f -u -v, f +u -v, f +u +v, f -u +v: (u, v) follow the face's
    // own axes, so (0,0) (1,0) (1,1) (0,1).
    std::vector<Vec2> per_vertex;
    for (int f = 0; f < 6; ++f)
        per_vertex.insert(per_vertex.end(), {{0, 0}, {1, 0}, {1, 1}, {0, 1}});
    m.set_vertex_uvs(per_vertex);
    return m;
}

static TriangleMesh load_obj(const std::string& path) {
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.vertex_color = false;
    config.mtl_search_path = "";
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, config))
        throw std::runtime_error(path + ": cannot read OBJ: " +
                                 (reader.Error().empty() ? "unknown error" : reader.Error()));
    const auto& attrib = reader.GetAttrib();
    TriangleMesh m;
    const size_t nv = attrib.vertices.size() / 3;
    if (nv == 0) throw std::runtime_error(path + ": OBJ has no vertices");
    for (size_t i = 0; i < nv; ++i)
        m.positions.push_back(
            {attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]});
    // OBJ indexes normals separately from positions; keep per-vertex normals only when every
    // corner uses the same normal index as its position index would allow (else flat shading).
    bool normals_ok = !attrib.normals.empty();
    // Texture coordinates are per corner: every corner must have one, else the mesh has none.
    bool uvs_ok = !attrib.texcoords.empty();
    std::vector<Vec3> normals(normals_ok ? nv : 0, Vec3(0.0f));
    for (const auto& shape : reader.GetShapes()) {
        for (const auto& idx : shape.mesh.indices) {
            if (idx.vertex_index < 0 || static_cast<size_t>(idx.vertex_index) >= nv)
                throw std::runtime_error(path + ": OBJ face index out of range");
            m.indices.push_back(static_cast<uint32_t>(idx.vertex_index));
            if (uvs_ok) {
                if (idx.texcoord_index < 0 ||
                    static_cast<size_t>(idx.texcoord_index) * 2 + 1 >= attrib.texcoords.size()) {
                    uvs_ok = false;
                    m.uvs.clear();
                } else {
                    const size_t k = static_cast<size_t>(idx.texcoord_index) * 2;
                    m.uvs.push_back({attrib.texcoords[k], attrib.texcoords[k + 1]});
                }
            }
            if (normals_ok) {
                if (idx.normal_index < 0 ||
                    static_cast<size_t>(idx.normal_index) * 3 + 2 >= attrib.normals.size()) {
                    normals_ok = false;
                    continue;
                }
                const size_t k = static_cast<size_t>(idx.normal_index) * 3;
                normals[idx.vertex_index] +=
                    Vec3(attrib.normals[k], attrib.normals[k + 1], attrib.normals[k + 2]);
            }
        }
    }
    if (m.indices.empty()) throw std::runtime_error(path + ": OBJ has no faces");
    if (normals_ok) {
        for (Vec3& n : normals) n = dot(n, n) > 0 ? normalize(n) : Vec3(0, 0, 1);
        m.normals = std::move(normals);
    }
    return m;
}

static TriangleMesh load_ply(const std::string& path) {
    PlyMesh ply;
    std::string error;
    if (!read_ply(path, ply, error)) throw std::runtime_error(error);
    TriangleMesh m;
    m.positions.reserve(ply.positions.size());
    for (const auto& p : ply.positions) m.positions.push_back({p[0], p[1], p[2]});
    for (const auto& n : ply.normals) m.normals.push_back(normalize(Vec3(n[0], n[1], n[2])));
    m.indices = std::move(ply.indices);
    if (m.indices.empty()) throw std::runtime_error(path + ": PLY has no faces");
    if (!ply.uvs.empty()) {
        std::vector<Vec2> per_vertex;
        per_vertex.reserve(ply.uvs.size());
        for (const auto& uv : ply.uvs) per_vertex.push_back({uv[0], uv[1]});
        m.set_vertex_uvs(per_vertex);
    }
    return m;
}

TriangleMesh load_mesh_file(const std::string& path, const std::string& name) {
    if (!std::filesystem::is_regular_file(path))
        throw std::runtime_error(path + ": file not found");
    std::string ext = std::filesystem::path(name.empty() ? path : name).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    TriangleMesh m;
    if (ext == ".obj")
        m = load_obj(path);
    else if (ext == ".ply")
        m = load_ply(path);
    else
        throw std::runtime_error(path + ": unknown mesh format '" + ext +
                                 "' (expected .obj or .ply)");
    for (const Vec3& p : m.positions)
        if (!is_finite(p))
            throw std::runtime_error(path + ": mesh has non-finite vertex positions");
    for (const Vec2& uv : m.uvs)
        if (!std::isfinite(uv.x) || !std::isfinite(uv.y))
            throw std::runtime_error(path + ": mesh has non-finite texture coordinates");
    return m;
}

} // namespace umbra
