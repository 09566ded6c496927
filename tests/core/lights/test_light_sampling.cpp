// Light sampling (issue 15): directions uniform over a triangle's solid angle, area lights whose
// sampled density and evaluated density agree (MIS needs both), and light selection whose
// probabilities are a distribution that sample() follows. References that do not trust the
// samplers: closed-form solid angles, and counting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/lights/light_sampler.h"
#include "core/sampling/spherical_triangle.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

// Where the ray p + t d meets triangle (a, b, c): barycentrics (b1, b2) and whether inside.
bool hits(const Vec3& p, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c, float* b1,
          float* b2) {
    const Vec3 e1 = b - a, e2 = c - a, s = cross(d, e2);
    const float det = dot(e1, s);
    if (std::fabs(det) < 1e-12f) return false;
    const Vec3 o = p - a;
    *b1 = dot(o, s) / det;
    const Vec3 q = cross(o, e1);
    *b2 = dot(d, q) / det;
    const float t = dot(e2, q) / det;
    const float eps = 1e-4f;
    return t > 0 && *b1 >= -eps && *b2 >= -eps && *b1 + *b2 <= 1 + eps;
}

TEST(SphericalTriangle, TheOctantSubtendsAnEighthOfTheSphere) {
    EXPECT_NEAR(spherical_triangle_area(Vec3(0.0f), {1, 0, 0}, {0, 1, 0}, {0, 0, 1}), M_PI / 2,
                1e-6);
    // Far away: the solid angle tends to area x cos / d^2.
    const double far = spherical_triangle_area({0, 0, 100}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0});
    EXPECT_NEAR(far, 0.5 / 1e4, 1e-7);
    EXPECT_EQ(spherical_triangle_area({0.2f, 0.2f, 0}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}), 0.0);
}

// Every sampled direction hits the triangle, and the directions are uniform in solid angle:
// the share falling in each of four sub-triangles (midpoint subdivision) is its solid angle's
// share, within four binomial standard errors.
TEST(SphericalTriangle, SamplesCoverTheTriangleUniformlyInSolidAngle) {
    const Vec3 a(-0.6f, 0, -0.2f), b(0.9f, 0.1f, -0.4f), c(0.1f, 0.05f, 1.1f);
    const Vec3 ab = (a + b) * 0.5f, bc = (b + c) * 0.5f, ca = (c + a) * 0.5f;
    const Vec3 sub[4][3] = {{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}};
    for (const Vec3& p : {Vec3(0.1f, 0.3f, 0.2f), Vec3(0.0f, 2.0f, 0.0f), Vec3(3, 0.5f, 2)}) {
        const double omega = spherical_triangle_area(p, a, b, c);
        double sum = 0;
        for (const auto& s : sub) sum += spherical_triangle_area(p, s[0], s[1], s[2]);
        ASSERT_NEAR(sum, omega, 1e-5 * omega);
        std::mt19937 rng(7);
        std::uniform_real_distribution<float> u01(0, 0x1.fffffep-1f);
        const int n = 200000;
        int count[4] = {}, missed = 0;
        for (int i = 0; i < n; ++i) {
            Vec3 d;
            double area;
            ASSERT_TRUE(sample_spherical_triangle(p, a, b, c, {u01(rng), u01(rng)}, &d, &area));
            ASSERT_NEAR(area, omega, 1e-9);
            float b1, b2;
            if (!hits(p, d, a, b, c, &b1, &b2)) {
                ++missed;
                continue;
            }
            for (int k = 0; k < 4; ++k)
                if (hits(p, d, sub[k][0], sub[k][1], sub[k][2], &b1, &b2)) {
                    ++count[k];
                    break;
                }
        }
        EXPECT_LT(missed, n / 10000);
        for (int k = 0; k < 4; ++k) {
            const double share =
                spherical_triangle_area(p, sub[k][0], sub[k][1], sub[k][2]) / omega;
            const double se = std::sqrt(share * (1 - share) / n);
            EXPECT_NEAR(double(count[k]) / n, share, 4 * se) << "sub-triangle " << k;
        }
    }
}

// An area light (a quad of two triangles, one-sided, facing -y) seen from points near and far:
// the mean of 1 / pdf over sample_light's samples is the solid angle the light subtends (from
// the closed form), and area_light_pdf gives back each sample's own density.
TEST(AreaLightSampling, DensityIntegratesToTheSolidAngleAndMatchesItsEvaluation) {
    TriangleMesh quad;
    quad.positions = {{-0.5f, 2, -0.4f}, {0.5f, 2, -0.4f}, {0.5f, 2, 0.4f}, {-0.5f, 2, 0.4f}};
    quad.indices = {0, 1, 2, 0, 2, 3};
    for (bool solid_angle : {true, false}) {
        Light light;
        light.type = LightType::Area;
        light.mesh = &quad;
        light.emission = Rgb(1.0f);
        light.solid_angle_sampling = solid_angle;
        prepare_area_light(light);
        for (const Vec3& p : {Vec3(0.1f, 1.9f, 0.05f), Vec3(0.3f, 1.5f, -0.2f), Vec3(1, 0, 2)}) {
            const double omega =
                spherical_triangle_area(p, quad.positions[0], quad.positions[1],
                                        quad.positions[2]) +
                spherical_triangle_area(p, quad.positions[0], quad.positions[2], quad.positions[3]);
            std::mt19937 rng(3);
            std::uniform_real_distribution<float> u01(0, 0x1.fffffep-1f);
            const int n = 100000;
            std::vector<double> inv;
            for (int i = 0; i < n; ++i) {
                LightSample ls;
                if (!sample_light(light, p, {u01(rng), u01(rng)}, &ls)) {
                    inv.push_back(0);
                    continue;
                }
                inv.push_back(1.0 / ls.pdf);
                const Vec3 q = p + ls.wi * ls.dist;
                // The triangle the point is most inside (points on the shared edge are in both).
                int tri = -1;
                float best = -1;
                for (int t = 0; t < 2; ++t) {
                    float b1, b2;
                    if (hits(p, ls.wi, quad.positions[quad.indices[3 * t]],
                             quad.positions[quad.indices[3 * t + 1]],
                             quad.positions[quad.indices[3 * t + 2]], &b1, &b2) &&
                        std::min({b1, b2, 1 - b1 - b2}) > best)
                        tri = t, best = std::min({b1, b2, 1 - b1 - b2});
                }
                ASSERT_GE(tri, 0);
                if (best < 1e-3f) continue; // on the edge: either triangle's density
                const float eval = area_light_pdf(light, p, q, {0, -1, 0}, tri);
                ASSERT_NEAR(eval, ls.pdf, 2e-3f * ls.pdf) << "at sample " << i;
            }
            const MeanError me = mean_error(inv);
            EXPECT_NEAR(me.mean, omega, 4 * me.stderr_ + 1e-6 * omega)
                << (solid_angle ? "solid angle" : "area") << " from " << p.x << "," << p.y;
        }
    }
}

std::vector<Light> light_set(TriangleMesh* quad) {
    std::vector<Light> lights;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-4, 4);
    for (int i = 0; i < 40; ++i) {
        Light l;
        l.type = i % 3 == 0 ? LightType::Spot : LightType::Point;
        l.position = {u(rng), u(rng) * 0.25f + 2, u(rng)};
        l.intensity = Rgb(std::pow(10.0f, u(rng) * 0.4f));
        l.cos_inner = 0.9f, l.cos_outer = 0.8f;
        lights.push_back(l);
    }
    Light area;
    area.type = LightType::Area;
    area.mesh = quad;
    area.emission = Rgb(5.0f);
    prepare_area_light(area);
    lights.push_back(area);
    Light sun;
    sun.type = LightType::Directional;
    sun.intensity = Rgb(2.0f);
    lights.push_back(sun);
    Light sky;
    sky.type = LightType::ConstantEnvironment;
    sky.radiance = Rgb(0.1f);
    lights.push_back(sky);
    return lights;
}

// In every mode the probabilities over all lights sum to one wherever the point is, sample()
// reports the probability pmf() gives, and the frequencies of the choices follow it.
TEST(LightSelection, ProbabilitiesSumToOneAndSampleFollowsThem) {
    TriangleMesh quad = make_quad();
    const std::vector<Light> lights = light_set(&quad);
    Bounds3 scene;
    scene.extend({-5, 0, -5}), scene.extend({5, 3, 5});
    for (LightSelection mode : {LightSelection::Tree, LightSelection::Power,
                                LightSelection::Uniform, LightSelection::Auto}) {
        const LightSampler sampler(lights, scene, mode);
        for (const Vec3& p : {Vec3(0.0f), Vec3(3, 2, -3), Vec3(-1, 2.1f, 0.5f)}) {
            double total = 0;
            for (size_t i = 0; i < lights.size(); ++i) {
                const float q = sampler.pmf(p, int(i));
                EXPECT_GT(q, 0) << "light " << i << " can never be chosen";
                total += q;
            }
            EXPECT_NEAR(total, 1.0, 1e-4);
            std::vector<int> count(lights.size());
            const int n = 200000;
            for (int k = 0; k < n; ++k) {
                float pmf;
                const int i = sampler.sample(p, (k + 0.5f) / n, &pmf);
                ASSERT_GE(i, 0);
                ASSERT_NEAR(pmf, sampler.pmf(p, i), 1e-5f * pmf);
                ++count[size_t(i)];
            }
            // Stratified u: each light's share within a few strata of its probability.
            for (size_t i = 0; i < lights.size(); ++i)
                EXPECT_NEAR(double(count[i]) / n, sampler.pmf(p, int(i)), 2e-4) << "light " << i;
        }
    }
    // The tree prefers what is near: light 0 is chosen several times as often from just under it
    // than from across the scene; by power alone, as often.
    const LightSampler tree(lights, scene, LightSelection::Tree),
        power(lights, scene, LightSelection::Power);
    const Vec3 under = lights[0].position - Vec3(0, 0.05f, 0), across = -lights[0].position;
    EXPECT_GT(tree.pmf(under, 0), 3 * tree.pmf(across, 0));
    EXPECT_EQ(power.pmf(under, 0), power.pmf(across, 0));
}

// With a few lights there is no choice: every light is sampled at every vertex, each with
// probability 1 (what MIS must use), and sample() has nothing to pick. Auto takes that up to
// kEveryLightUpTo lights and chooses beyond.
TEST(LightSelection, FewLightsAreEachSampledWithProbabilityOne) {
    TriangleMesh quad = make_quad();
    const std::vector<Light> many = light_set(&quad);
    const std::vector<Light> few(many.end() - 3, many.end()); // area, sun, sky
    Bounds3 scene;
    scene.extend({-5, 0, -5}), scene.extend({5, 3, 5});
    for (LightSelection mode : {LightSelection::All, LightSelection::Auto}) {
        const LightSampler sampler(few, scene, mode);
        EXPECT_TRUE(sampler.every_light());
        for (size_t i = 0; i < few.size(); ++i) EXPECT_EQ(sampler.pmf(Vec3(1, 1, 1), int(i)), 1);
        float pmf = 7;
        EXPECT_EQ(sampler.sample(Vec3(0.0f), 0.3f, &pmf), -1);
        EXPECT_EQ(pmf, 0);
    }
    std::vector<Light> five(many.end() - 5, many.end());
    EXPECT_FALSE(LightSampler(five, scene, LightSelection::Auto).every_light());
    EXPECT_FALSE(LightSampler(few, scene, LightSelection::Power).every_light());
}

} // namespace
} // namespace umbra::test
