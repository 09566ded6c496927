#include "core/scene/shading_point.h"

#include <cmath>

namespace umbra {

namespace {

ShadingPoint still_shading_point(const SceneObject& obj, const SurfaceHit& hit, const Vec3& p,
                                 float width) {
    ShadingPoint sp;
    if (obj.is_sphere) {
        const Sphere& s = obj.sphere;
        const Vec3 d = normalize(p - s.center);
        const Vec2 uv = sphere_uv(s, d);
        sp.tex.u = uv.x, sp.tex.v = uv.y;
        // u spans the equator (2 pi r), v a meridian (pi r): their geometric mean.
        sp.tex.width = width / (3.14159265f * s.radius * 1.41421356f);
        sp.dpdu = cross(s.axis_y, d) * (6.2831853f * s.radius);
        sp.dpdv = cross(d, sp.dpdu) * 0.5f;
        return sp;
    }
    if (obj.curves) {
        // u runs root to tip along the curve, v across it (0.5 on its axis).
        const CurveSet& c = *obj.curves;
        const size_t s = hit.primitive;
        sp.tex.u = c.segment_u0[s] + c.segment_du[s] * hit.u;
        sp.tex.v = 0.5f;
        const Vec3 along = c.points[c.segment_start[s] + 1].p - c.points[c.segment_start[s]].p;
        const float du = c.segment_du[s] > 0 ? c.segment_du[s] : 1.0f;
        sp.dpdu = along / du;
        sp.dpdv = cross(hit.ng, sp.dpdu);
        const float len = length(sp.dpdu);
        sp.tex.width = len > 0 ? width / len : 0;
        return sp;
    }
    const TriangleMesh& m = *obj.mesh;
    const size_t k = 3 * size_t(hit.primitive);
    const Vec2 t0 = m.uvs[k], t1 = m.uvs[k + 1], t2 = m.uvs[k + 2];
    const float w0 = 1 - hit.u - hit.v;
    sp.tex.u = t0.x * w0 + t1.x * hit.u + t2.x * hit.v;
    sp.tex.v = t0.y * w0 + t1.y * hit.u + t2.y * hit.v;
    const Vec3& p0 = m.positions[m.indices[k]];
    const Vec3 e1 = m.positions[m.indices[k + 1]] - p0, e2 = m.positions[m.indices[k + 2]] - p0;
    const float du1 = t1.x - t0.x, dv1 = t1.y - t0.y, du2 = t2.x - t0.x, dv2 = t2.y - t0.y;
    const float det = du1 * dv2 - du2 * dv1;
    const float area = length(cross(e1, e2));
    // Texture units per world unit over the triangle: sqrt(uv area / world area).
    sp.tex.width = area > 0 ? width * std::sqrt(std::fabs(det) / area) : 0;
    if (det != 0) {
        const float inv = 1 / det;
        sp.dpdu = (e1 * dv2 - e2 * dv1) * inv;
        sp.dpdv = (e2 * du1 - e1 * du2) * inv;
    } else {
        const Frame f(hit.ng);
        sp.dpdu = f.s, sp.dpdv = f.t;
    }
    return sp;
}

} // namespace

ShadingPoint shading_point(const SceneObject& obj, const SurfaceHit& hit, const Vec3& p,
                           float width, float time) {
    if (hit.instance >= 0) {
        // In the prototype's space, then back out through the instance's map.
        const Mat4& m = obj.instances[size_t(hit.instance)];
        SurfaceHit local = hit;
        local.ng = normalize(Motion::normal(obj.instance_inverse[size_t(hit.instance)], hit.ng));
        // A footprint `width` wide in the world is width / (the instance's mean scale) wide in
        // the prototype.
        const float scale = mean_scale(m);
        ShadingPoint sp = still_shading_point(
            obj, local, Motion::point(obj.instance_inverse[size_t(hit.instance)], p),
            scale > 0 ? width / scale : width);
        sp.dpdu = Motion::vector(m, sp.dpdu);
        sp.dpdv = Motion::vector(m, sp.dpdv);
        return sp;
    }
    if (!obj.motion.moves()) return still_shading_point(obj, hit, p, width);
    const Mat4 m = obj.motion.at(time);
    ShadingPoint sp = still_shading_point(obj, hit, Motion::point(Motion::inverse(m), p), width);
    sp.dpdu = Motion::vector(m, sp.dpdu);
    sp.dpdv = Motion::vector(m, sp.dpdv);
    return sp;
}

Vec3 bend_normal(const Vec3& ns, const Vec3& ng, const ShadingPoint& sp, const Vec3& tn) {
    Vec3 t = sp.dpdu - ns * dot(ns, sp.dpdu);
    if (dot(t, t) < 1e-20f) return ns;
    t = normalize(t);
    Vec3 b = cross(ns, t);
    if (dot(b, sp.dpdv) < 0) b = -b; // a mirrored UV layout
    const Vec3 n = normalize(t * tn.x + b * tn.y + ns * tn.z);
    return dot(n, ng) > 1e-3f ? n : ns;
}

} // namespace umbra
