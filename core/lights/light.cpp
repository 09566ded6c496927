#include "core/lights/light.h"

#include <ImfArray.h>
#include <ImfRgbaFile.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "core/io/image_length_check.h"
#include "core/math/motion.h"
#include "core/sampling/spherical_triangle.h"
#include "core/sampling/warp.h"

namespace umbra {
namespace {

// Lat-long parameterisation: u around +Y starting at -Z, v from the zenith (0) to the nadir (1).
Vec2 dir_to_uv(const Vec3& d, float* sin_theta) {
    const float theta = std::acos(std::clamp(d.y, -1.0f, 1.0f));
    float phi = std::atan2(d.x, -d.z);
    if (phi < 0) phi += 2 * kPi;
    *sin_theta = std::sin(theta);
    return {phi / (2 * kPi), theta / kPi};
}
Vec3 uv_to_dir(Vec2 uv, float* sin_theta) {
    const float theta = uv.y * kPi, phi = uv.x * 2 * kPi;
    *sin_theta = std::sin(theta);
    return {*sin_theta * std::sin(phi), std::cos(theta), -*sin_theta * std::cos(phi)};
}

Rgb lookup(const EnvironmentImage& img, Vec2 uv) {
    const int x = std::min(int(uv.x * img.width), img.width - 1);
    const int y = std::min(int(uv.y * img.height), img.height - 1);
    return img.pixels[size_t(y) * img.width + x];
}

// Whether a point on triangle (a, b, c) is sampled by solid angle from p, and the solid angle.
// Only close to the triangle (within three times its radius around its centre) does the
// density by area, d^2 / cos, vary enough across it to matter; farther, the cheaper area
// sampling is as good (bench/RESULTS.md, "Light sampling"). sample_light and area_light_pdf
// both decide here, so they agree.
bool by_solid_angle(const Light& light, const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                    double* omega) {
    if (!light.solid_angle_sampling) return false;
    const Vec3 centre = (a + b + c) * (1.0f / 3);
    const Vec3 da = a - centre, db = b - centre, dc = c - centre, dp = p - centre;
    const float r2 = std::max({dot(da, da), dot(db, db), dot(dc, dc)});
    if (dot(dp, dp) > 9 * r2) return false;
    *omega = spherical_triangle_area(p, a, b, c);
    return *omega >= kMinSphericalTriangle && *omega <= kMaxSphericalTriangle;
}

// Triangle `tri` of an area light where it is at shutter position `time`.
void triangle_at(const Light& light, size_t tri, float time, Vec3 v[3]) {
    const uint32_t* idx = &light.mesh->indices[3 * tri];
    if (light.mesh->deforms()) {
        for (int k = 0; k < 3; ++k) v[k] = light.mesh->position_at(idx[k], time);
        return;
    }
    for (int k = 0; k < 3; ++k) v[k] = light.mesh->positions[idx[k]];
    if (light.motion && light.motion->moves()) {
        // Interpolating the map and then placing the vertex is interpolating the placed
        // vertices (the map is affine in its entries): where Embree has the triangle.
        const Mat4 m = light.motion->at(time);
        for (int k = 0; k < 3; ++k) v[k] = Motion::point(m, v[k]);
    }
}

// The density by area of a point on triangle `tri` of a moving emitter at `time`: the
// triangle's pick by its area at the frame, over its area at `time`.
float moving_area_density(const Light& light, size_t tri, const Vec3 v[3]) {
    const float area = 0.5f * length(cross(v[1] - v[0], v[2] - v[0]));
    return area > 0 ? light.triangles.pmf(tri) / area : 0.0f;
}

} // namespace

void prepare_area_light(Light& light) {
    std::vector<float> areas(light.mesh->triangle_count());
    for (size_t i = 0; i < areas.size(); ++i) areas[i] = light.mesh->triangle_area(i);
    light.triangles = Distribution1D(std::move(areas));
    light.area = light.mesh->area();
}

Rgb area_light_emission(const Light& light, const Vec3& n, const Vec3& w) {
    return (light.two_sided || dot(n, w) > 0) ? light.emission : Rgb(0.0f);
}

bool sample_light(const Light& light, const Vec3& p, Vec2 u, LightSample* out, float time) {
    Vec3 position = light.position, direction = light.direction;
    if (!light.motion_position.empty()) {
        size_t i;
        float f;
        motion_segment(time, light.motion_position.size(), &i, &f);
        position = light.motion_position[i] * (1 - f) + light.motion_position[i + 1] * f;
        direction =
            normalize(light.motion_direction[i] * (1 - f) + light.motion_direction[i + 1] * f);
    }
    switch (light.type) {
    case LightType::Point: {
        const Vec3 d = position - p;
        const float d2 = dot(d, d);
        out->dist = std::sqrt(d2);
        out->wi = d / out->dist;
        out->li = light.intensity / d2;
        out->pdf = 1;
        return true;
    }
    case LightType::Spot: {
        const Vec3 d = position - p;
        const float d2 = dot(d, d);
        out->dist = std::sqrt(d2);
        out->wi = d / out->dist;
        const float c = dot(-out->wi, direction);
        float falloff = 0;
        if (light.blender_spot) {
            if (c > light.cos_outer) {
                falloff = c;
                const float t = c - light.cos_outer;
                if (t < light.blender_smooth && light.blender_smooth > 0) {
                    const float x = t / light.blender_smooth;
                    falloff *= x * x * (3 - 2 * x);
                }
            }
        } else if (c >= light.cos_inner)
            falloff = 1;
        else if (c > light.cos_outer) {
            const float x = (c - light.cos_outer) / (light.cos_inner - light.cos_outer);
            falloff = x * x * (3 - 2 * x); // smoothstep
        }
        out->li = light.intensity * (falloff / d2);
        out->pdf = 1;
        return falloff > 0;
    }
    case LightType::Directional:
        out->wi = -direction;
        if (light.tan_half_angle > 0) {
            const Frame f(direction);
            const Vec2 d = sample_uniform_disk(u);
            const float r = light.tan_half_angle;
            out->wi = -normalize(direction + f.s * (d.x * r) + f.t * (d.y * r));
        }
        out->dist = kInfinity;
        out->li = light.intensity;
        out->pdf = 1;
        return true;
    case LightType::Area: {
        // Pick a triangle by area and reuse u.x's position within its bin for the rest.
        size_t tri = 0;
        const float x = light.triangles.sample_continuous(u.x, nullptr, &tri);
        const float reused =
            std::clamp(x * float(light.triangles.size()) - float(tri), 0.0f, 0x1.fffffep-1f);
        Vec3 v[3];
        triangle_at(light, tri, time, v);
        const Vec3 &a = v[0], &bb = v[1], &c = v[2];
        const Vec3 n = normalize(cross(bb - a, c - a));
        Vec3 q;
        float pdf = 0;
        double omega;
        if (by_solid_angle(light, p, a, bb, c, &omega)) {
            // Uniform over the triangle's solid angle: the point is where the direction meets
            // the triangle's plane.
            Vec3 wi;
            double area;
            if (!sample_spherical_triangle(p, a, bb, c, {reused, u.y}, &wi, &area)) return false;
            const float along = dot(n, wi);
            if (along == 0) return false;
            const float t = dot(n, a - p) / along;
            if (!(t > 0)) return false;
            q = p + wi * t;
            pdf = float(double(light.triangles.pmf(tri)) / area);
        } else {
            const Vec2 b = sample_uniform_triangle({reused, u.y});
            q = a * b.x + bb * b.y + c * (1 - b.x - b.y);
        }
        const Vec3 d = q - p;
        const float d2 = dot(d, d);
        if (d2 <= 0) return false;
        out->dist = std::sqrt(d2);
        out->wi = d / out->dist;
        const float cos_l = std::fabs(dot(n, out->wi));
        if (cos_l <= 0) return false;
        out->li = area_light_emission(light, n, -out->wi);
        // By area, the density is the same whichever triangle, d^2 / (cos A), for an emitter
        // that stands still; a moving one's triangles change their areas with time.
        if (pdf > 0)
            out->pdf = pdf;
        else if (light.moves())
            out->pdf = moving_area_density(light, tri, v) * d2 / cos_l;
        else
            out->pdf = d2 / (cos_l * light.area);
        if (!(out->pdf > 0)) return false;
        return !is_black(out->li);
    }
    case LightType::ConstantEnvironment:
        out->wi = sample_uniform_sphere(u);
        out->dist = kInfinity;
        out->li = light.radiance;
        out->pdf = kInv4Pi;
        return true;
    case LightType::ImageEnvironment: {
        float pdf_uv;
        const Vec2 uv = light.image->distribution.sample(u, &pdf_uv);
        float sin_theta;
        const Vec3 local = uv_to_dir(uv, &sin_theta);
        if (sin_theta <= 0 || pdf_uv <= 0) return false;
        out->wi = normalize(light.world_to_env.inverse().vector(local));
        out->dist = kInfinity;
        out->li = lookup(*light.image, uv) * light.radiance;
        out->pdf = pdf_uv / (2 * kPi * kPi * sin_theta);
        return true;
    }
    }
    return false;
}

float area_light_pdf(const Light& light, const Vec3& p, const Vec3& hit, const Vec3& n,
                     int triangle, float time) {
    const bool known = triangle >= 0 && size_t(triangle) < light.triangles.size();
    Vec3 v[3];
    if (known) {
        triangle_at(light, size_t(triangle), time, v);
        double omega;
        if (by_solid_angle(light, p, v[0], v[1], v[2], &omega))
            return float(double(light.triangles.pmf(size_t(triangle))) / omega);
    }
    const Vec3 d = hit - p;
    const float d2 = dot(d, d);
    const float cos_l = std::fabs(dot(n, d)) / std::sqrt(d2);
    if (cos_l <= 0) return 0;
    if (light.moves())
        return known ? moving_area_density(light, size_t(triangle), v) * d2 / cos_l : 0;
    return d2 / (cos_l * light.area);
}

Rgb environment_radiance(const Light& light, const Vec3& dir) {
    if (light.type == LightType::ConstantEnvironment) return light.radiance;
    float sin_theta;
    const Vec2 uv = dir_to_uv(normalize(light.world_to_env.vector(dir)), &sin_theta);
    return lookup(*light.image, uv) * light.radiance;
}

float environment_pdf(const Light& light, const Vec3& dir) {
    if (light.type == LightType::ConstantEnvironment) return kInv4Pi;
    float sin_theta;
    const Vec2 uv = dir_to_uv(normalize(light.world_to_env.vector(dir)), &sin_theta);
    if (sin_theta <= 0) return 0;
    return light.image->distribution.pdf(uv) / (2 * kPi * kPi * sin_theta);
}

std::shared_ptr<EnvironmentImage> load_environment_exr(const std::string& path) {
    if (!std::filesystem::is_regular_file(path))
        throw std::runtime_error(path + ": file not found");
    check_image_lengths(path);
    auto img = std::make_shared<EnvironmentImage>();
    try {
        Imf::RgbaInputFile file(path.c_str());
        const Imath::Box2i dw = file.dataWindow();
        img->width = dw.max.x - dw.min.x + 1;
        img->height = dw.max.y - dw.min.y + 1;
        if (img->width <= 0 || img->height <= 0) throw std::runtime_error("empty data window");
        // Checked before anything is allocated: a header can claim any size.
        constexpr int64_t kMaxPixels = int64_t(1) << 26; // 8192 x 8192
        if (int64_t(img->width) * img->height > kMaxPixels)
            throw std::runtime_error("data window of " + std::to_string(img->width) + " x " +
                                     std::to_string(img->height) +
                                     " pixels is over the limit of 8192 x 8192 for an environment");
        Imf::Array2D<Imf::Rgba> px(img->height, img->width);
        file.setFrameBuffer(&px[0][0] - dw.min.x - dw.min.y * img->width, 1, img->width);
        file.readPixels(dw.min.y, dw.max.y);
        img->pixels.resize(size_t(img->width) * img->height);
        for (int y = 0; y < img->height; ++y)
            for (int x = 0; x < img->width; ++x) {
                const Imf::Rgba& p = px[y][x];
                Rgb c(float(p.r), float(p.g), float(p.b));
                if (!is_finite(c)) c = Rgb(0.0f);
                img->pixels[size_t(y) * img->width + x] = max(c, Rgb(0.0f));
            }
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(path + ": cannot read environment EXR: " + e.what());
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": cannot read environment EXR: " + e.what());
    }
    std::vector<float> w(img->pixels.size());
    for (int y = 0; y < img->height; ++y) {
        const float sin_theta = std::sin(kPi * (y + 0.5f) / img->height);
        for (int x = 0; x < img->width; ++x)
            w[size_t(y) * img->width + x] =
                luminance(img->pixels[size_t(y) * img->width + x]) * sin_theta;
    }
    img->distribution = Distribution2D(w, img->width, img->height);
    return img;
}

} // namespace umbra
