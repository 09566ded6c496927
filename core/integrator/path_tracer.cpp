// The path's steps (docs/architecture.md, "A path's steps"; section numbers are
// docs/estimator.md's). A sample's path is a PathState walked segment by segment (§2): the media
// along the segment (§2, §2.1, §3.0), then the event at its end (a medium collision, the
// environment or a surface: §2, §2.2, §3, §5.1), then Russian roulette (§2). Light sampling is in
// next_event.cpp, the caster-event strategy in caster_events.h.
#include "core/integrator/path_tracer.h"

#include <algorithm>
#include <cmath>

#include "core/integrator/caster_events.h"
#include "core/scene/shading_point.h"
#include "core/materials/bsdf.h"
#include "core/sampling/warp.h"

namespace umbra {
namespace {

// Offsets ray origins off surfaces, scaled to the hit's magnitude to stay robust far from the
// origin.
Vec3 offset_origin(const Vec3& p, const Vec3& n, const Vec3& dir) {
    const float eps = 1e-4f * std::max(1.0f, max_component(max(p, -p)));
    return p + n * (dot(n, dir) >= 0 ? eps : -eps);
}

// Past a surface the ray goes through without an event: not a bounce.
Vec3 step_through(const Vec3& p, const Vec3& d) {
    return p + d * (1e-4f * std::max(1.0f, max_component(max(p, -p))));
}

// A medium's phase function, as next-event estimation sees it.
class PhaseScattering final : public Scattering {
public:
    PhaseScattering(const Vec3& wo, float g) : wo_(wo), g_(g) {}
    Rgb f(const Vec3& wi) const override { return Rgb(henyey_greenstein(dot(wo_, wi), g_)); }
    float pdf(const Vec3& wi) const override { return henyey_greenstein(dot(wo_, wi), g_); }

private:
    Vec3 wo_;
    float g_;
};

// A surface's BSDF times the cosine in its shading frame. One rule for light and BSDF sampling
// (§7): a direction counts only where the geometric and the shading normal agree on its side
// (reflection or transmission). Applied to one strategy alone, the two would estimate different
// integrals near terminators of smooth-shaded meshes and MIS would converge to neither; applied
// to both, shading normals never leak light through the surface.
class SurfaceScattering final : public Scattering {
public:
    SurfaceScattering(const Material& mat, const Frame& frame, const Vec3& wo_world, const Vec3& ng)
        : mat_(mat), frame_(frame), wo_(frame.to_local(wo_world)), ng_(ng),
          cos_wo_geometric_(dot(wo_world, ng)) {}
    bool sides_agree(const Vec3& wi_world, const Vec3& wi_local) const {
        const float g = dot(wi_world, ng_) * cos_wo_geometric_;
        return g != 0 && (g > 0) == (wi_local.z * wo_.z > 0);
    }
    Rgb f(const Vec3& wi) const override {
        const Vec3 l = frame_.to_local(wi);
        if (!sides_agree(wi, l)) return Rgb(0.0f);
        return bsdf_eval(mat_, wo_, l) * std::fabs(l.z);
    }
    float pdf(const Vec3& wi) const override { return bsdf_pdf(mat_, wo_, frame_.to_local(wi)); }
    const Vec3& wo() const { return wo_; }

private:
    const Material& mat_;
    const Frame& frame_;
    Vec3 wo_, ng_;
    float cos_wo_geometric_;
};

} // namespace

PathTracer::PathTracer(const Scene& scene)
    : scene_(scene), num_casters_(int(scene.shadow_layers.casters.size())) {
    const Camera& cam = scene.camera;
    pixel_spread_ = 2 * std::tan(cam.fov_y_degrees * 0.5f * 0.017453292f) / float(cam.height);
    for (size_t m = 0; m < scene.medium_caster.size(); ++m)
        if (scene.medium_caster[m] >= 0) {
            caster_media_ |= uint64_t(1) << m;
            caster_media_of_[scene.medium_caster[m]] |= uint64_t(1) << m; // instances: several
        }
}

bool PathTracer::intersect(const Ray& ray, uint32_t skipped, RenderStats& stats,
                           SurfaceHit* hit) const {
    ++stats.rays;
    // A skipped caster is transparent for the rest of the path.
    return scene_.accel->intersect(ray, 0.0f, kInfinity, hit, skipped);
}

// One sample: its path, and the skip branches its caster events leave, each walked the same way.
class PathTracer::Walk {
public:
    Walk(const PathTracer& pt, const Ray& ray, PathContext ctx)
        : pt_(pt), scene_(pt.scene_), settings_(scene_.settings), layers_(scene_.shadow_layers),
          media_(*scene_.medium_set), ctx_(ctx), rng_(ctx.sampler.rng()),
          tracking_(layers_.catchers.empty()), events_(layers_.caster_events),
          first_(ctx.out.size()) {
        s_.ray = ray;
        s_.prev_p = ray.o;
        s_.cone_spread = pt.pixel_spread_;
        // Chromatic media: a hero channel samples free flights, spectral MIS weighs the others
        // (§2.1); `beta` stays the balance-heuristic throughput.
        if (chromatic_) s_.spectral.hero = std::min(int(rng_.uniform() * 3), 2);
    }

    PathResult run() {
        for (;;) {
            while (segment() && survives()) {
            }
            if (branches_ == 0) break;
            s_ = branch_[--branches_]; // a skip branch left by a caster event (§2.2)
            ctx_.sampler.set_dimension(s_.dimension);
        }
        return finish();
    }

private:
    // What a segment found: the surface at its end, the medium collision before it, and what
    // equiangular sampling already took of the light along it (§3.0).
    struct Segment {
        SurfaceHit hit;
        bool found = false;
        MediumEvent ev;
        EquiangularSegment eq;
        bool emission_taken = false; // the light at the segment's end is already counted
        bool aimed = false;          // the segment's equiangular light sample was taken
    };
    // How a path goes on after an event.
    enum class Next {
        Bounce, // scattered: roulette, then the next segment
        Resume, // a caster's skip branch took over at the event: the next segment, no roulette
        End,
    };

    // §2: one segment of the path, from ray.o to the next surface; false when the path ends.
    bool segment() {
        for (;;) {
            Segment seg;
            seg.found = pt_.intersect(s_.ray, s_.cs.skipped, ctx_.stats, &seg.hit);
            if (media_.size()) track_media(seg);
            const Next next = seg.ev.collided ? medium_event(seg)
                              : seg.found     ? surface_event(seg)
                                              : environment(seg);
            if (next != Next::Resume) return next == Next::Bounce && !is_black(s_.beta);
        }
    }

    // §2, §2.1, §3.0: the media along the segment up to the surface. A real collision in a FRESH
    // caster medium may be skipped, turning it into a null collision, and tracking goes on
    // from there.
    void track_media(Segment& seg) {
        const float tmax = seg.found ? seg.hit.t : 1e30f;
        float tmin = s_.resume_t;
        s_.resume_t = 0;
        if (settings_.equiangular)
            seg.eq = pt_.equiangular_segment(s_.ray, tmin, tmax, s_.ignored_media, tracking_);
        if (seg.eq.medium >= 0) equiangular(seg);
        for (;;) {
            seg.ev = media_.delta_track(s_.ray, tmin, tmax, s_.ignored_media, rng_, ts_,
                                        chromatic_ ? &s_.spectral : nullptr,
                                        emissive_ ? &gathered_ : nullptr);
            if (emissive_) flush_emission();
            if (chromatic_) apply_spectral();
            if (!seg.ev.collided) break;
            const int c = scene_.medium_caster[seg.ev.medium];
            // Alpha counts what the camera meets, skipped or not: the skipped half of the paths
            // is reweighted in the layers, not in the main image's coverage.
            seen_by_camera();
            if (!is_fresh(c) || !meet_caster(c, s_.ray, s_.cone_width, seg.ev.t)) break;
            tmin = seg.ev.t;
        }
    }

    // §3.0: along a homogeneous medium, the light the segment ends on (an area light, or the
    // environment) comes with the medium's exact transmittance, whether or not the path
    // collides, instead of only on the paths that fly through: a lamp seen through fog is no
    // longer all or nothing. And on the camera's segment, equiangular sampling's share of the
    // light scattered along it (the collision takes distance sampling's): that is where a halo
    // is seen directly; deeper the extra light sample costs more than it saves
    // (bench/RESULTS.md, "Equiangular sampling").
    void equiangular(Segment& seg) {
        const EquiangularSegment& eq = seg.eq;
        const float transmittance = std::exp(-eq.sigma_t * (eq.b - eq.a));
        if (seg.found) {
            const SceneObject& obj = scene_.objects[seg.hit.object];
            if (obj.area_light >= 0 && !is_fresh(obj.caster) &&
                (s_.depth > 0 || obj.visible_to_camera)) {
                const Light& light = scene_.lights[obj.area_light];
                const Vec3 p = s_.ray.at(seg.hit.t);
                const Rgb le = area_light_emission(light, seg.hit.ng, -s_.ray.d);
                const float w =
                    emission_weight(area_light_pdf(light, s_.prev_p, p, seg.hit.ng,
                                                   seg.hit.primitive, s_.ray.time) *
                                    scene_.light_sampler.pmf(s_.prev_p, obj.area_light));
                add_emission(s_.beta * le * (w * transmittance), obj.area_light);
                seg.emission_taken = true;
            }
        } else if (scene_.environment >= 0) {
            add_emission(environment_light(transmittance), scene_.environment);
            seg.emission_taken = true;
        }
        seg.aimed = s_.depth == 0 && s_.depth + 1 <= settings_.max_depth;
        if (seg.aimed) {
            const Medium& m = media_.medium(eq.medium);
            pt_.equiangular_light(eq, m.g, m.albedo, light_request(s_.ray.o, Vec3(0.0f), 1), ctx_);
        }
    }

    // The environment seen along the ray, MIS-weighted against light sampling (§3), times
    // `factor` (a medium's transmittance).
    Rgb environment_light(float factor) const {
        const Light& env = scene_.lights[scene_.environment];
        const float w = emission_weight(environment_pdf(env, s_.ray.d) *
                                        scene_.light_sampler.pmf(s_.prev_p, scene_.environment));
        return s_.beta * environment_radiance(env, s_.ray.d) * (w * factor);
    }

    // The path left the scene.
    Next environment(const Segment& seg) {
        if (scene_.environment >= 0 && !seg.emission_taken)
            add_emission(environment_light(1), scene_.environment);
        return Next::End;
    }

    // §2, §3: a real collision in a medium: its light, then a new direction by the phase
    // function.
    Next medium_event(const Segment& seg) {
        const MediumEvent& ev = seg.ev;
        seen_by_camera();
        record_met(scene_.medium_caster[ev.medium]);
        on_vertex(scene_.medium_catcher[ev.medium], scene_.medium_caster[ev.medium]);
        const Medium& m = media_.medium(ev.medium);
        const Vec3 p = s_.ray.at(ev.t);
        const Rgb beta_event = s_.beta;
        s_.beta *= media_.albedo_at(ev.medium, s_.ray, ev.t);
        // A deferred caster's skip branch resumes tracking from the collision.
        auto skip_after_light = [&] {
            if (events_.deferred() < 0 || !choose_after_light(beta_event)) return false;
            s_.resume_t = ev.t;
            return true;
        };
        if (s_.depth + 1 > settings_.max_depth || is_black(s_.beta))
            return skip_after_light() ? Next::Resume : Next::End;
        ++s_.depth;
        const Vec3 wo = -s_.ray.d;
        LightRequest req = light_request(p, Vec3(0.0f), 0);
        req.eq = seg.aimed && seg.eq.medium == ev.medium ? &seg.eq : nullptr;
        req.t = ev.t;
        pt_.direct_light(req, PhaseScattering(wo, m.g), ctx_);
        if (skip_after_light()) {
            --s_.depth;
            return Next::Resume;
        }
        float pdf;
        const Vec3 wi = sample_henyey_greenstein(wo, m.g, ctx_.sampler.get2d(), &pdf);
        // f / pdf = 1 for the phase function: beta is unchanged.
        s_.specular = false;
        s_.prev_pdf = pdf;
        s_.prev_p = p;
        s_.ray = {p, wi, s_.ray.time};
        s_.cone_width += s_.cone_spread * ev.t;
        s_.cone_spread += 0.25f;
        return Next::Bounce;
    }

    // §2, §3, §5.1, §7: the surface at the segment's end: pass through it (hidden from the
    // camera, or a skipped caster), take its emission, its light, then a new direction by its
    // BSDF in its shading frame.
    Next surface_event(const Segment& seg) {
        const SurfaceHit& hit = seg.hit;
        const SceneObject& obj = scene_.objects[hit.object];
        const Vec3 p = s_.ray.at(hit.t);
        const float cone_at_hit = s_.cone_width + s_.cone_spread * hit.t;
        if (s_.depth == 0 && !obj.visible_to_camera) {
            // Hidden from the camera: the camera ray goes on as if it were not there.
            s_.ray.o = step_through(p, s_.ray.d);
            s_.cone_width = cone_at_hit;
            return Next::Resume;
        }
        seen_by_camera();
        // Pass through: not a bounce, and MIS still refers to the last real vertex.
        Ray through = s_.ray;
        through.o = step_through(p, s_.ray.d);
        if (is_fresh(obj.caster) && meet_caster(obj.caster, through, cone_at_hit, 0.0f)) {
            s_.ray = through;
            s_.cone_width = cone_at_hit;
            return Next::Resume;
        }
        const Rgb beta_event = s_.beta;
        auto skip_after_light = [&] {
            if (events_.deferred() < 0 || !choose_after_light(beta_event)) return false;
            s_.ray = through;
            s_.cone_width = cone_at_hit;
            return true;
        };
        record_met(obj.caster);
        on_vertex(obj.catcher, obj.caster);
        // Textured inputs are read into a copy: the BSDF code sees plain numbers.
        const std::vector<TextureBinding>& textures = scene_.material_textures[obj.material];
        Material textured;
        ShadingPoint sp;
        Vec3 tangent_normal(0, 0, 1);
        if (!textures.empty()) {
            textured = scene_.materials[obj.material];
            sp = shading_point(obj, hit, p, cone_at_hit, s_.ray.time);
            apply_textures(textures, scene_.textures, sp.tex, &textured, &tangent_normal);
        }
        const Material& mat = textures.empty() ? scene_.materials[obj.material] : textured;
        const Vec3 wo_world = -s_.ray.d;
        const Vec3 n = hit.ng;
        surface_emission(seg, obj, mat, p, wo_world);
        if (mat.type == MaterialType::Emission || s_.depth + 1 > settings_.max_depth)
            return skip_after_light() ? Next::Resume : Next::End; // emitters absorb
        ++s_.depth;
        Vec3 ns = shading_normal(obj, hit);
        if (tangent_normal.z < 1) ns = bend_normal(ns, n, sp, tangent_normal);
        const Frame frame(ns);
        const SurfaceScattering scattering(mat, frame, wo_world, n);
        if (!bsdf_is_delta(mat)) pt_.direct_light(light_request(p, n, 0), scattering, ctx_);
        if (skip_after_light()) {
            --s_.depth;
            return Next::Resume;
        }
        const float u_lobe = ctx_.sampler.get1d();
        BsdfSample bs;
        if (!bsdf_sample(mat, scattering.wo(), u_lobe, ctx_.sampler.get2d(), &bs)) return Next::End;
        const Vec3 wi = frame.to_world(bs.wi);
        if (!scattering.sides_agree(wi, bs.wi)) return Next::End;
        s_.beta *= bs.weight;
        s_.specular = bs.delta;
        s_.prev_pdf = bs.pdf;
        s_.prev_p = p;
        s_.ray = {offset_origin(p, n, wi), wi, s_.ray.time};
        s_.cone_width = cone_at_hit;
        if (!bs.delta)
            s_.cone_spread += mat.type == MaterialType::Diffuse ? 0.25f : 0.5f * mat.roughness;
        return Next::Bounce;
    }

    // §3: a surface's emission met by the path: an area light's, MIS-weighted against light
    // sampling, or a textured emission's, which no light samples (scene.cpp).
    void surface_emission(const Segment& seg, const SceneObject& obj, const Material& mat,
                          const Vec3& p, const Vec3& wo_world) {
        const Vec3& n = seg.hit.ng;
        if (obj.area_light >= 0 && !seg.emission_taken) {
            const Light& light = scene_.lights[obj.area_light];
            const Rgb le = area_light_emission(light, n, wo_world);
            if (!is_black(le)) {
                const float w = emission_weight(
                    area_light_pdf(light, s_.prev_p, p, n, seg.hit.primitive, s_.ray.time) *
                    scene_.light_sampler.pmf(s_.prev_p, obj.area_light));
                add_emission(s_.beta * le * w, obj.area_light);
            }
        }
        if (obj.area_light < 0 && !is_black(mat.emission) &&
            (mat.two_sided || dot(n, wo_world) > 0))
            add_emission(s_.beta * mat.emission, -1);
    }

    // The shading frame's normal: the mesh's interpolated normal where it has one (placed where
    // the mesh is at the path's time), else the geometric one.
    Vec3 shading_normal(const SceneObject& obj, const SurfaceHit& hit) const {
        const Vec3 n = hit.ng;
        if (!obj.mesh || obj.mesh->normals.empty()) return n;
        const float time = s_.ray.time;
        const uint32_t* idx = &obj.mesh->indices[3 * hit.primitive];
        const float w0 = 1 - hit.u - hit.v;
        Vec3 n0 = obj.mesh->normals[idx[0]], n1 = obj.mesh->normals[idx[1]],
             n2 = obj.mesh->normals[idx[2]];
        if (obj.mesh->deforms()) {
            // Where the deforming mesh is at the path's time.
            n0 = normalize(obj.mesh->normal_at(idx[0], time));
            n1 = normalize(obj.mesh->normal_at(idx[1], time));
            n2 = normalize(obj.mesh->normal_at(idx[2], time));
        }
        if (hit.instance >= 0) {
            // Each corner's normal placed as a mesh written out would have it, then
            // interpolated: instances shade as the same objects written out.
            const Mat4& m = obj.instances[size_t(hit.instance)];
            n0 = normalize(Motion::normal(m, n0)), n1 = normalize(Motion::normal(m, n1));
            n2 = normalize(Motion::normal(m, n2));
        }
        Vec3 ns = n0 * w0 + n1 * hit.u + n2 * hit.v;
        if (obj.motion.moves()) ns = Motion::normal(obj.motion.at(time), ns);
        ns = normalize(ns);
        return dot(ns, n) < 0 ? -ns : ns;
    }

    // §2: Russian roulette on the throughput, after a few events. On the physical throughput:
    // the skip/interact weights (2x each at p = 1/2) must not keep paths alive longer than in a
    // standard render. Only paths whose throughput fell below rr_threshold are at risk, and
    // survivors carry the threshold (a weight window's lower bound): in dense smoke of albedo
    // 0.9, killing a tenth of the paths at every event once past rr_depth made the multiple
    // scattering twice as noisy (bench/RESULTS.md). A floor of 2 % still bounds bright paths'
    // length.
    bool survives() {
        if (s_.depth < settings_.rr_depth) return true;
        const float q = std::max(0.02f, 1 - max_component(s_.beta) /
                                                (s_.choice_weight * settings_.rr_threshold));
        if (rng_.uniform() < q) return false;
        s_.beta /= 1 - q;
        return true;
    }

    PathResult finish() {
        ctx_.stats.density_lookups += ts_.density_lookups;
        ContributionList& out = ctx_.out;
        if (excluded_)
            out.erase(
                std::remove_if(out.begin() + long(first_), out.end(),
                               [&](const LayerContribution& c) { return c.mask & excluded_; }),
                out.end());
        for (size_t i = first_; i < out.size(); ++i)
            if (out[i].mask == 0) result_.radiance += out[i].value;
        return result_;
    }

    // ---- the caster events (§2.2) -------------------------------------------------------
    bool is_fresh(int c) const {
        return tracking_ && c >= 0 && !((s_.cs.skipped | s_.cs.interacted) >> c & 1);
    }
    // A FRESH caster met: true if the path goes on through it. `branch_ray` and `branch_cone`
    // are where a skip branch starts: past the surface, or at the collision (`t`) in a medium.
    bool meet_caster(int c, const Ray& branch_ray, float branch_cone, float t) {
        const CasterEventPolicy::Action action = events_.decide(
            pt_.caster_media_of_[c] != 0, s_.cs.skipped != 0, branches_ < kMaxCasters);
        if (action == CasterEventPolicy::Action::Choose) return skip_caster(c);
        s_.cs.interacted |= 1u << c;
        if (action == CasterEventPolicy::Action::LightFirst) {
            events_.defer(c, ctx_.sampler.dimension());
            return false;
        }
        PathState& b = branch_[branches_++];
        b = s_;
        b.ray = branch_ray;
        b.cone_width = branch_cone;
        b.resume_t = t;
        b.ignored_media = s_.ignored_media | pt_.caster_media_of_[c];
        b.dimension = ctx_.sampler.dimension();
        b.cs.interacted &= ~(1u << c);
        b.cs.skipped |= 1u << c;
        return false;
    }
    // Choose: skipped (transparent from now on) or interacted with, each with its
    // probability; the throughput carries the inverse.
    bool skip_caster(int c) {
        const float p = layers_.skip_probability[c];
        if (rng_.uniform() < p) {
            s_.cs.skipped |= 1u << c;
            s_.ignored_media |= pt_.caster_media_of_[c];
            s_.beta /= p;
            s_.choice_weight /= p;
            return true;
        }
        s_.cs.interacted |= 1u << c;
        s_.beta /= 1 - p;
        s_.choice_weight /= 1 - p;
        return false;
    }
    // Light first: the event's emission and next-event estimate were taken as the interact
    // branch's, with weight 1; now the path chooses how it goes on. True: it skips, from
    // `beta_event` (the throughput the event was met with).
    bool choose_after_light(const Rgb& beta_event) {
        const int c = events_.take();
        const float p = layers_.skip_probability[c];
        if (rng_.uniform() < p) {
            s_.cs.interacted &= ~(1u << c);
            s_.cs.skipped |= 1u << c;
            s_.ignored_media |= pt_.caster_media_of_[c];
            s_.beta = beta_event / p;
            s_.choice_weight /= p;
            ctx_.sampler.set_dimension(events_.deferred_dimension());
            return true;
        }
        s_.beta /= 1 - p;
        s_.choice_weight /= 1 - p;
        return false;
    }
    // Scattering on a caster before the first catcher vertex is an ordinary interaction: the
    // caster stays FRESH for the layers, and the scattered AOVs record it.
    void record_met(int c) {
        if (!tracking_ && c >= 0) s_.cs.met |= 1u << c;
    }
    // §5.1: with catchers, casters are ordinary objects until the path's first vertex on a
    // catcher; light gathered before it goes to the main image only. That vertex starts
    // tracking, and is where no-self-shadow looks (§5.2). (Without catchers a vertex on a caster is
    // always an INTERACTED event, whose layers are zero anyway.)
    void on_vertex(bool is_catcher, int caster) {
        if (!is_catcher || tracking_) return;
        tracking_ = true;
        if (caster >= 0 && (layers_.no_self_shadow >> caster & 1)) excluded_ |= 1u << caster;
    }

    // ---- light the path meets (§3, §3.1, §4) ---------------------------------------------
    // Emission reached by the path (not by a shadow ray) belongs to the layer of the casters
    // it skipped: FRESH casters were not crossed (alpha = 1) and interacted ones are out.
    void add_emission(const Rgb& v, int light) {
        if (!is_black(v) && !(s_.cs.skipped & excluded_))
            ctx_.out.push_back(
                {s_.cs.skipped, v, s_.cs.interacted | s_.cs.met, scene_.split_of(light, s_.depth)});
    }
    // MIS weight of emission found by the path itself; `light_pdf` is the density with which
    // light sampling would have chosen the same direction.
    float emission_weight(float light_pdf) const {
        if (s_.specular || settings_.direct_lighting == DirectLighting::BsdfOnly) return 1.0f;
        if (settings_.direct_lighting == DirectLighting::LightOnly) return 0.0f;
        return power_heuristic(s_.prev_pdf, light_pdf);
    }
    // Emission an emissive medium gave along the last tracked stretch. Light a caster emits is
    // light the path gets by interacting with it (§3.1): it counts as INTERACTED for that
    // contribution, so no layer containing it receives the light.
    void flush_emission() {
        for (uint64_t ms = gathered_.media; ms; ms &= ms - 1) {
            const int m = __builtin_ctzll(ms);
            const int c = scene_.medium_caster[m];
            const uint32_t own = c >= 0 ? 1u << c : 0u;
            const Rgb v = s_.beta * gathered_.value[m];
            if (!is_black(v) && !(s_.cs.skipped & excluded_))
                ctx_.out.push_back({s_.cs.skipped, v, s_.cs.interacted | s_.cs.met | own,
                                    scene_.split_of(-1, s_.depth)});
        }
        gathered_.media = 0;
    }
    // §2.1: a tracked stretch's spectral factor, renormalised so that r keeps mean 1.
    void apply_spectral() {
        s_.beta *= s_.spectral.factor;
        s_.r *= s_.spectral.factor;
        const float s = mean(s_.r);
        if (s > 0) {
            s_.beta /= s;
            s_.r /= s;
        } else {
            s_.beta = Rgb(0.0f);
        }
        s_.spectral.r_path = s_.r;
        s_.spectral.factor = Rgb(1.0f);
    }
    // A next-event estimate at p, for a vertex `extra_depth` events past the path's depth.
    LightRequest light_request(const Vec3& p, const Vec3& offset_n, int extra_depth) const {
        return {p, offset_n, s_.ray.time, s_.cs, tracking_, s_.depth + extra_depth, s_.beta};
    }
    void seen_by_camera() {
        if (s_.depth == 0) result_.alpha = 1;
    }

    const PathTracer& pt_;
    const Scene& scene_;
    const RenderSettings& settings_;
    const ShadowLayerSettings& layers_;
    const MediumSet& media_;
    PathContext ctx_;
    Pcg32& rng_;
    PathState s_;
    PathResult result_;
    TrackingStats ts_;
    bool tracking_;         // past the first catcher vertex (or no catchers): casters are tracked
    uint32_t excluded_ = 0; // no self-shadow: layers containing these casters get nothing
    CasterEventPolicy events_;
    PathState branch_[kMaxCasters];
    int branches_ = 0;
    const bool chromatic_ = media_.chromatic();
    const bool emissive_ = media_.emissive();
    EmissionGather gathered_;
    size_t first_;
};

PathResult PathTracer::trace(Ray ray, Sampler& sampler, RenderStats& stats,
                             ContributionList& out) const {
    return Walk(*this, ray, {sampler, stats, out}).run();
}

} // namespace umbra
