#include "core/geometry/accel.h"

#include <algorithm>
#include <cstdint>
#include <embree3/rtcore.h>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace umbra {
namespace {

void embree_error(void*, RTCError code, const char* message) {
    // Embree reports misuse asynchronously; surfacing it loudly beats a silent black render.
    fprintf(stderr, "umbra: Embree error %d: %s\n", static_cast<int>(code), message ? message : "");
}

RTCDevice shared_device() {
    static std::once_flag once;
    static RTCDevice device = nullptr;
    std::call_once(once, [] {
        device = rtcNewDevice("verbose=0");
        if (!device) throw std::runtime_error("cannot create Embree device");
        rtcSetDeviceErrorFunction(device, embree_error, nullptr);
    });
    return device;
}

// An intersect context that carries which casters to pass through and collects those crossed.
struct CasterContext {
    RTCIntersectContext base; // first: Embree hands filters a pointer to it
    uint32_t pass_through = 0;
    uint32_t crossed = 0;
};

// What a filtered geometry is: a caster (or -1) and its coverage (or none).
struct FilterData {
    int caster = -1;
    int object = -1;
    const SurfaceCoverage* coverage = nullptr;
};

void surface_filter(const RTCFilterFunctionNArguments* args) {
    auto* ctx = reinterpret_cast<CasterContext*>(args->context);
    const auto* data = static_cast<const FilterData*>(args->geometryUserPtr);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        if (data->coverage) {
            const Ray ray{
                {RTCRayN_org_x(args->ray, args->N, i), RTCRayN_org_y(args->ray, args->N, i),
                 RTCRayN_org_z(args->ray, args->N, i)},
                {RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i),
                 RTCRayN_dir_z(args->ray, args->N, i)},
                RTCRayN_time(args->ray, args->N, i)};
            SurfaceHit hit;
            hit.t = RTCRayN_tfar(args->ray, args->N, i);
            hit.object = data->object;
            hit.primitive = RTCHitN_primID(args->hit, args->N, i);
            hit.u = RTCHitN_u(args->hit, args->N, i);
            hit.v = RTCHitN_v(args->hit, args->N, i);
            if (!data->coverage->covered(ray, hit)) {
                args->valid[i] = 0; // a hole: traversal goes on behind it
                continue;
            }
        }
        if (data->caster < 0 || !(ctx->pass_through >> data->caster & 1))
            continue; // a blocker like any other surface
        ctx->crossed |= 1u << data->caster;
        args->valid[i] = 0; // reject the hit: traversal goes on behind it
    }
}

// A context that records every hit it is offered and rejects it, so one traversal enumerates
// all crossings of a ray (Embree calls context filters only in scenes built with
// RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION).
struct CrossingContext {
    RTCIntersectContext base; // first: Embree hands filters a pointer to it
    const std::vector<const TriangleMesh*>* meshes = nullptr;
    std::vector<Crossing>* out = nullptr;
};

void crossing_filter(const RTCFilterFunctionNArguments* args) {
    auto* ctx = reinterpret_cast<CrossingContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1) continue;
        const unsigned geom = RTCHitN_geomID(args->hit, args->N, i);
        const unsigned prim = RTCHitN_primID(args->hit, args->N, i);
        const TriangleMesh* mesh = geom < ctx->meshes->size() ? (*ctx->meshes)[geom] : nullptr;
        bool front = true;
        if (mesh) {
            const uint32_t* idx = &mesh->indices[3 * prim];
            const Vec3& p0 = mesh->positions[idx[0]];
            const Vec3 ng = cross(mesh->positions[idx[1]] - p0, mesh->positions[idx[2]] - p0);
            const Vec3 d{RTCRayN_dir_x(args->ray, args->N, i), RTCRayN_dir_y(args->ray, args->N, i),
                         RTCRayN_dir_z(args->ray, args->N, i)};
            front = dot(ng, d) < 0;
        }
        ctx->out->push_back({RTCRayN_tfar(args->ray, args->N, i), front});
        args->valid[i] = 0; // reject: traversal goes on and offers every other hit
    }
}

} // namespace

struct Accel::Impl {
    RTCScene scene = nullptr;
    // Per Embree geometry id. Normals are computed here from our own data rather than taken from
    // Embree's Ng, so that their orientation (counter-clockwise = front) is ours to define.
    struct Geom {
        int object = -1;
        const TriangleMesh* mesh = nullptr;
        const CurveSet* curves = nullptr;
        Sphere sphere;
        const Motion* motion = nullptr; // moving geometry, or null
        int instance = -1;              // an instance: its index, and its world-from-object map
        const Mat4* placement = nullptr;
    };
    std::vector<RTCScene> prototypes; // instanced geometry's own scenes, released with ours
    std::vector<Geom> geoms;
    std::vector<const TriangleMesh*> meshes;          // per geometry id, for crossing facings
    std::vector<std::unique_ptr<FilterData>> filters; // stable addresses for Embree's user data
    // Casters and partly covered surfaces get the filter; others are plain blockers.
    void attach_filter(RTCGeometry g, int object, int caster, const SurfaceCoverage* coverage) {
        if (caster < 0 && !coverage) return;
        filters.push_back(std::make_unique<FilterData>(FilterData{caster, object, coverage}));
        rtcSetGeometryUserData(g, filters.back().get());
        rtcSetGeometryIntersectFilterFunction(g, surface_filter);
        rtcSetGeometryOccludedFilterFunction(g, surface_filter);
    }
    void record(unsigned id, const Geom& g) {
        if (geoms.size() <= id) geoms.resize(id + 1);
        geoms[id] = g;
        if (meshes.size() <= id) meshes.resize(id + 1, nullptr);
        meshes[id] = g.mesh;
    }
};

Accel::Accel(bool robust) : impl_(std::make_unique<Impl>()) {
    impl_->scene = rtcNewScene(shared_device());
    if (robust)
        rtcSetSceneFlags(impl_->scene,
                         RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
}

Accel::~Accel() {
    if (impl_->scene) rtcReleaseScene(impl_->scene);
    for (RTCScene p : impl_->prototypes) rtcReleaseScene(p);
}

namespace {

RTCGeometry new_triangles(const TriangleMesh& mesh) {
    RTCGeometry g = rtcNewGeometry(shared_device(), RTC_GEOMETRY_TYPE_TRIANGLE);
    float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.positions.size()));
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        vb[3 * i] = mesh.positions[i].x;
        vb[3 * i + 1] = mesh.positions[i].y;
        vb[3 * i + 2] = mesh.positions[i].z;
    }
    unsigned* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                mesh.triangle_count()));
    for (size_t i = 0; i < mesh.indices.size(); ++i) ib[i] = mesh.indices[i];
    return g;
}

RTCGeometry new_curves(const CurveSet& c) {
    RTCGeometry g = rtcNewGeometry(shared_device(), c.style == CurveStyle::Flat
                                                        ? RTC_GEOMETRY_TYPE_FLAT_LINEAR_CURVE
                                                        : RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE);
    float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 4 * sizeof(float), c.points.size()));
    for (size_t i = 0; i < c.points.size(); ++i) {
        vb[4 * i] = c.points[i].p.x;
        vb[4 * i + 1] = c.points[i].p.y;
        vb[4 * i + 2] = c.points[i].p.z;
        vb[4 * i + 3] = c.points[i].radius;
    }
    unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT, sizeof(unsigned), c.segment_count()));
    for (size_t i = 0; i < c.segment_count(); ++i) ib[i] = c.segment_start[i];
    return g;
}

} // namespace

void Accel::place(RTCGeometry proto, const std::vector<Mat4>* instances, int object, int caster,
                  const SurfaceCoverage* coverage, const TriangleMesh* mesh,
                  const CurveSet* curves) {
    impl_->attach_filter(proto, object, caster, coverage);
    rtcCommitGeometry(proto);
    if (!instances || instances->empty()) {
        const unsigned id = rtcAttachGeometry(impl_->scene, proto);
        rtcReleaseGeometry(proto);
        Impl::Geom geom;
        geom.object = object, geom.mesh = mesh, geom.curves = curves;
        impl_->record(id, geom);
        return;
    }
    RTCScene child = rtcNewScene(shared_device());
    rtcSetSceneBuildQuality(child, RTC_BUILD_QUALITY_HIGH);
    rtcAttachGeometry(child, proto);
    rtcReleaseGeometry(proto);
    rtcCommitScene(child);
    impl_->prototypes.push_back(child);
    for (size_t k = 0; k < instances->size(); ++k) {
        RTCGeometry inst = rtcNewGeometry(shared_device(), RTC_GEOMETRY_TYPE_INSTANCE);
        rtcSetGeometryInstancedScene(inst, child);
        // Our Mat4 is row-major with the translation in the last column: its first 12 floats are
        // Embree's 3x4 row-major form.
        rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, (*instances)[k].m.data());
        rtcCommitGeometry(inst);
        const unsigned id = rtcAttachGeometry(impl_->scene, inst);
        rtcReleaseGeometry(inst);
        Impl::Geom geom;
        geom.object = object, geom.mesh = mesh, geom.curves = curves;
        geom.instance = int(k), geom.placement = &(*instances)[k];
        impl_->record(id, geom);
    }
}

void Accel::add_instanced_mesh(const TriangleMesh& mesh, const std::vector<Mat4>& instances,
                               int object, int caster, const SurfaceCoverage* coverage) {
    place(new_triangles(mesh), &instances, object, caster, coverage, &mesh, nullptr);
}

void Accel::add_curves(const CurveSet& curves, int object, int caster,
                       const std::vector<Mat4>* instances) {
    place(new_curves(curves), instances, object, caster, nullptr, nullptr, &curves);
}

void Accel::add_mesh(const TriangleMesh& mesh, int object, int caster,
                     const SurfaceCoverage* coverage, const Motion* motion) {
    RTCGeometry g = rtcNewGeometry(shared_device(), RTC_GEOMETRY_TYPE_TRIANGLE);
    // A deforming mesh carries all its motion in its step vertices (the loader folds its
    // object's transforms in).
    if ((motion && !motion->moves()) || mesh.deforms()) motion = nullptr;
    const size_t steps = mesh.deforms() ? mesh.step_positions.size()
                         : motion       ? motion->steps.size()
                                        : 1;
    if (steps > 1) rtcSetGeometryTimeStepCount(g, unsigned(steps));
    // Embree may read 16 bytes past the last vertex with SSE loads; Vec3 arrays from std::vector
    // are followed by allocator slack in practice, but copy into padded buffers to be safe.
    for (size_t k = 0; k < steps; ++k) {
        float* vb = static_cast<float*>(
            rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, unsigned(k), RTC_FORMAT_FLOAT3,
                                    3 * sizeof(float), mesh.positions.size()));
        for (size_t i = 0; i < mesh.positions.size(); ++i) {
            const Vec3 p = mesh.deforms() ? mesh.step_positions[k][i]
                           : motion       ? Motion::point(motion->steps[k], mesh.positions[i])
                                          : mesh.positions[i];
            vb[3 * i] = p.x;
            vb[3 * i + 1] = p.y;
            vb[3 * i + 2] = p.z;
        }
    }
    unsigned* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                mesh.triangle_count()));
    for (size_t i = 0; i < mesh.indices.size(); ++i) ib[i] = mesh.indices[i];
    impl_->attach_filter(g, object, caster, coverage);
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    impl_->record(id, {object, &mesh, nullptr, {}, motion});
}

void Accel::add_sphere(const Sphere& sphere, int object, int caster,
                       const SurfaceCoverage* coverage, const Motion* motion) {
    RTCGeometry g = rtcNewGeometry(shared_device(), RTC_GEOMETRY_TYPE_SPHERE_POINT);
    if (motion && !motion->moves()) motion = nullptr;
    const size_t steps = motion ? motion->steps.size() : 1;
    if (motion) rtcSetGeometryTimeStepCount(g, unsigned(steps));
    for (size_t k = 0; k < steps; ++k) {
        float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_VERTEX, unsigned(k), RTC_FORMAT_FLOAT4, 4 * sizeof(float), 1));
        Vec3 c = sphere.center;
        float r = sphere.radius;
        if (motion) {
            // The loader lets spheres move only by similarities: any axis's stretch is the scale.
            c = Motion::point(motion->steps[k], c);
            r *= length(Motion::vector(motion->steps[k], Vec3(1, 0, 0)));
        }
        vb[0] = c.x, vb[1] = c.y, vb[2] = c.z;
        vb[3] = r;
    }
    impl_->attach_filter(g, object, caster, coverage);
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    impl_->record(id, {object, nullptr, nullptr, sphere, motion});
}

void Accel::commit() {
    rtcCommitScene(impl_->scene);
}

Bounds3 Accel::bounds() const {
    RTCBounds b;
    rtcGetSceneBounds(impl_->scene, &b);
    Bounds3 out;
    if (b.lower_x <= b.upper_x) out.lo = {b.lower_x, b.lower_y, b.lower_z};
    if (b.lower_x <= b.upper_x) out.hi = {b.upper_x, b.upper_y, b.upper_z};
    return out;
}

static void fill_ray(RTCRay& r, const Ray& ray, float tmin, float tmax) {
    r.org_x = ray.o.x, r.org_y = ray.o.y, r.org_z = ray.o.z;
    r.dir_x = ray.d.x, r.dir_y = ray.d.y, r.dir_z = ray.d.z;
    r.tnear = tmin;
    r.tfar = tmax;
    r.time = ray.time;
    r.mask = 0xffffffffu;
    r.id = 0;
    r.flags = 0;
}

// A closest-hit query's ray with no hit yet.
static RTCRayHit make_ray_hit(const Ray& ray, float tmin, float tmax) {
    RTCRayHit rh;
    fill_ray(rh.ray, ray, tmin, tmax);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    return rh;
}

bool Accel::intersect(const Ray& ray, float tmin, float tmax, SurfaceHit* hit,
                      uint32_t pass_through) const {
    CasterContext cc;
    rtcInitIntersectContext(&cc.base);
    cc.pass_through = pass_through;
    RTCRayHit rh = make_ray_hit(ray, tmin, tmax);
    rtcIntersect1(impl_->scene, &cc.base, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit->t = rh.ray.tfar;
    // An instance's hit names the instance at the top level, its geometry in the prototype.
    const bool instanced = rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID;
    const Impl::Geom& g = impl_->geoms[instanced ? rh.hit.instID[0] : rh.hit.geomID];
    hit->object = g.object;
    hit->primitive = rh.hit.primID;
    hit->instance = g.instance;
    if (g.mesh || g.curves) {
        Vec3 n;
        if (g.mesh && g.mesh->deforms()) {
            // The triangle where it is at the ray's time.
            const uint32_t* idx = &g.mesh->indices[3 * rh.hit.primID];
            const Vec3 p0 = g.mesh->position_at(idx[0], ray.time);
            n = cross(g.mesh->position_at(idx[1], ray.time) - p0,
                      g.mesh->position_at(idx[2], ray.time) - p0);
        } else if (g.mesh) {
            const uint32_t* idx = &g.mesh->indices[3 * rh.hit.primID];
            const Vec3& p0 = g.mesh->positions[idx[0]];
            n = cross(g.mesh->positions[idx[1]] - p0, g.mesh->positions[idx[2]] - p0);
        } else if (g.curves->style == CurveStyle::Flat) {
            // A ribbon turned to face the ray: its normal is the ray's, reversed, in any space.
            n = -ray.d;
        } else {
            // Embree's own normal (in the prototype's space for an instance).
            n = Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
        }
        // Where the triangle is at the ray's time: its normal moves with the map.
        const bool facing = g.curves && g.curves->style == CurveStyle::Flat;
        if (g.motion && !facing) n = Motion::normal(g.motion->at(ray.time), n);
        if (g.placement && !facing) n = Motion::normal(*g.placement, n);
        hit->ng = normalize(n);
    } else {
        const Vec3 c =
            g.motion ? Motion::point(g.motion->at(ray.time), g.sphere.center) : g.sphere.center;
        hit->ng = normalize(ray.at(hit->t) - c);
    }
    hit->u = rh.hit.u;
    hit->v = rh.hit.v;
    return true;
}

bool Accel::occluded(const Ray& ray, float tmin, float tmax, uint32_t pass_through,
                     uint32_t* crossed) const {
    CasterContext cc;
    rtcInitIntersectContext(&cc.base);
    cc.pass_through = pass_through;
    RTCRay r;
    fill_ray(r, ray, tmin, tmax);
    rtcOccluded1(impl_->scene, &cc.base, &r);
    if (crossed) *crossed |= cc.crossed;
    return r.tfar < 0; // Embree sets tfar to -inf on a hit
}

void Accel::all_crossings(const Ray& ray, float tmin, float tmax,
                          std::vector<Crossing>& out) const {
    out.clear();
    CrossingContext cc;
    rtcInitIntersectContext(&cc.base);
    cc.base.filter = crossing_filter;
    cc.meshes = &impl_->meshes;
    cc.out = &out;
    RTCRayHit rh = make_ray_hit(ray, tmin, tmax);
    rtcIntersect1(impl_->scene, &cc.base, &rh);
    std::sort(out.begin(), out.end());
}

} // namespace umbra
