#include "core/materials/bsdf.h"

#include <cmath>
#include <complex>

#include "core/sampling/warp.h"

namespace umbra {
namespace {

float fresnel_dielectric(float cos_i, float eta) {
    cos_i = std::clamp(cos_i, -1.0f, 1.0f);
    if (cos_i < 0) {
        eta = 1 / eta;
        cos_i = -cos_i;
    }
    const float sin2_t = (1 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1) return 1;
    const float cos_t = std::sqrt(1 - sin2_t);
    const float r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    const float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (r_parl * r_parl + r_perp * r_perp);
}

float fresnel_complex(float cos_i, float eta, float k) {
    using C = std::complex<float>;
    cos_i = std::clamp(cos_i, 0.0f, 1.0f);
    const C n(eta, k);
    const float sin2_i = 1 - cos_i * cos_i;
    const C sin2_t = sin2_i / (n * n);
    const C cos_t = std::sqrt(C(1) - sin2_t);
    const C r_parl = (n * cos_i - cos_t) / (n * cos_i + cos_t);
    const C r_perp = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    return 0.5f * (std::norm(r_parl) + std::norm(r_perp));
}

Rgb conductor_fresnel(const Material& m, float cos_i) {
    if (!m.use_complex_ior) {
        // Schlick's approximation with the albedo as normal-incidence reflectance.
        const float c = 1 - std::clamp(cos_i, 0.0f, 1.0f);
        const float c5 = c * c * c * c * c;
        return m.albedo + (Rgb(1.0f) - m.albedo) * c5;
    }
    return {fresnel_complex(cos_i, m.eta.x, m.k.x), fresnel_complex(cos_i, m.eta.y, m.k.y),
            fresnel_complex(cos_i, m.eta.z, m.k.z)};
}

// Trowbridge-Reitz (GGX), isotropic, with visible-normal sampling (Heitz 2018).
float alpha_of(const Material& m) {
    return std::max(1e-4f, m.roughness * m.roughness);
}

float ggx_d(const Vec3& wm, float a) {
    const float c2 = wm.z * wm.z;
    if (c2 <= 0) return 0;
    const float t = (wm.x * wm.x + wm.y * wm.y) / (a * a) + c2;
    return 1 / (kPi * a * a * t * t);
}
float ggx_lambda(const Vec3& w, float a) {
    const float c2 = w.z * w.z;
    if (c2 <= 0) return 0;
    const float tan2 = (1 - c2) / c2;
    return 0.5f * (std::sqrt(1 + a * a * tan2) - 1);
}
float ggx_g1(const Vec3& w, float a) {
    return 1 / (1 + ggx_lambda(w, a));
}
float ggx_g(const Vec3& wo, const Vec3& wi, float a) {
    return 1 / (1 + ggx_lambda(wo, a) + ggx_lambda(wi, a));
}
// Density of visible normals seen from wo.
float ggx_pdf_visible(const Vec3& wo, const Vec3& wm, float a) {
    return ggx_g1(wo, a) / std::fabs(wo.z) * ggx_d(wm, a) * std::fabs(dot(wo, wm));
}
Vec3 ggx_sample_visible(const Vec3& wo, float a, Vec2 u) {
    const Vec3 wh = normalize(Vec3(a * wo.x, a * wo.y, wo.z));
    const Vec3 t1 = wh.z < 0.9999f ? normalize(cross(Vec3(0, 0, 1), wh)) : Vec3(1, 0, 0);
    const Vec3 t2 = cross(wh, t1);
    Vec2 p = sample_uniform_disk(u);
    const float h = std::sqrt(1 - p.x * p.x);
    const float s = 0.5f * (1 + wh.z);
    p.y = (1 - s) * h + s * p.y;
    const float pz = std::sqrt(std::max(0.0f, 1 - p.x * p.x - p.y * p.y));
    const Vec3 nh = t1 * p.x + t2 * p.y + wh * pz;
    return normalize(Vec3(a * nh.x, a * nh.y, std::max(1e-6f, nh.z)));
}

bool is_mirror(const Material& m) {
    return m.roughness < 0.02f;
}

Vec3 reflect(const Vec3& wo) {
    return {-wo.x, -wo.y, wo.z};
}

} // namespace

bool bsdf_is_delta(const Material& m) {
    return m.type == MaterialType::Dielectric ||
           (m.type == MaterialType::Conductor && is_mirror(m));
}

Rgb bsdf_eval(const Material& m, const Vec3& wo, const Vec3& wi) {
    switch (m.type) {
    case MaterialType::Diffuse:
        // Two-sided: both directions must be on the same side.
        if (wo.z * wi.z <= 0) return Rgb(0.0f);
        return m.albedo * kInvPi;
    case MaterialType::Conductor: {
        if (is_mirror(m) || wo.z * wi.z <= 0) return Rgb(0.0f);
        Vec3 o = wo, i = wi;
        if (o.z < 0) o.z = -o.z, i.z = -i.z;
        Vec3 wm = o + i;
        if (dot(wm, wm) == 0) return Rgb(0.0f);
        wm = normalize(wm);
        const float a = alpha_of(m);
        return conductor_fresnel(m, dot(o, wm)) * (ggx_d(wm, a) * ggx_g(o, i, a) / (4 * o.z * i.z));
    }
    default:
        return Rgb(0.0f);
    }
}

float bsdf_pdf(const Material& m, const Vec3& wo, const Vec3& wi) {
    switch (m.type) {
    case MaterialType::Diffuse:
        if (wo.z * wi.z <= 0) return 0;
        return cosine_hemisphere_pdf(std::fabs(wi.z));
    case MaterialType::Conductor: {
        if (is_mirror(m) || wo.z * wi.z <= 0) return 0;
        Vec3 o = wo, i = wi;
        if (o.z < 0) o.z = -o.z, i.z = -i.z;
        Vec3 wm = o + i;
        if (dot(wm, wm) == 0) return 0;
        wm = normalize(wm);
        return ggx_pdf_visible(o, wm, alpha_of(m)) / (4 * std::fabs(dot(o, wm)));
    }
    default:
        return 0;
    }
}

bool bsdf_sample(const Material& m, const Vec3& wo, float u_lobe, Vec2 u, BsdfSample* out) {
    if (wo.z == 0) return false;
    const float side = wo.z > 0 ? 1.0f : -1.0f;
    switch (m.type) {
    case MaterialType::Diffuse: {
        Vec3 wi = sample_cosine_hemisphere(u);
        wi.z *= side;
        out->wi = wi;
        out->pdf = cosine_hemisphere_pdf(std::fabs(wi.z));
        out->weight = m.albedo;
        out->delta = false;
        return out->pdf > 0;
    }
    case MaterialType::Conductor: {
        Vec3 o = wo;
        o.z *= side;
        if (is_mirror(m)) {
            Vec3 wi = reflect(o);
            out->weight = conductor_fresnel(m, o.z);
            wi.z *= side;
            out->wi = wi;
            out->pdf = 1;
            out->delta = true;
            return true;
        }
        const float a = alpha_of(m);
        const Vec3 wm = ggx_sample_visible(o, a, u);
        const Vec3 wi = wm * (2 * dot(o, wm)) - o;
        if (wi.z <= 0) return false;
        const float pdf = ggx_pdf_visible(o, wm, a) / (4 * std::fabs(dot(o, wm)));
        if (pdf <= 0) return false;
        const Rgb f =
            conductor_fresnel(m, dot(o, wm)) * (ggx_d(wm, a) * ggx_g(o, wi, a) / (4 * o.z * wi.z));
        out->wi = {wi.x, wi.y, wi.z * side};
        out->pdf = pdf;
        out->weight = f * (wi.z / pdf);
        out->delta = false;
        return true;
    }
    case MaterialType::Dielectric: {
        // Smooth glass: choose reflection or refraction in proportion to Fresnel, so the
        // weight is just the tint (no division by a probability that could be tiny).
        const float eta = m.ior;
        const float f = fresnel_dielectric(wo.z, eta);
        if (u_lobe < f) {
            out->wi = reflect(wo);
            out->weight = Rgb(1.0f);
        } else {
            const bool entering = wo.z > 0;
            const float e = entering ? eta : 1 / eta;
            const float cos_i = std::fabs(wo.z);
            const float sin2_t = (1 - cos_i * cos_i) / (e * e);
            if (sin2_t >= 1) return false;
            const float cos_t = std::sqrt(1 - sin2_t);
            const Vec3 wi = Vec3(-wo.x / e, -wo.y / e, entering ? -cos_t : cos_t);
            out->wi = normalize(wi);
            // Radiance is scaled by 1/eta^2 crossing the interface; this renderer traces
            // from the camera and reports radiance, so apply it.
            out->weight = m.transmittance / (e * e);
        }
        out->pdf = 1;
        out->delta = true;
        return true;
    }
    case MaterialType::Emission:
        return false;
    }
    return false;
}

} // namespace umbra
