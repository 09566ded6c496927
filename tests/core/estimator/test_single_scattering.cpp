// A closed form for the medium code that does not trust the estimator: single scattering
// (max_depth 1) in a homogeneous slab lit by a directional light from straight above and seen
// from straight above. Light reaching depth s is E exp(-sigma_t s); it scatters back towards the
// camera with sigma_s / (4 pi) (isotropic) and is attenuated by exp(-sigma_t s) on the way out:
//   L = integral_0^d sigma_s E / (4 pi) exp(-2 sigma_t s) ds
//     = albedo E / (8 pi) (1 - exp(-2 sigma_t d)).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/test_support.h"

namespace umbra::test {
namespace {

TEST(SingleScattering, HomogeneousSlabUnderADirectionalLight) {
    const double sigma_t = 1.5, d = 1.0, E = 3.0;
    const double albedo[3] = {0.9, 0.6, 0.3};
    std::vector<std::vector<double>> means(3);
    for (int k = 0; k < 8; ++k) {
        auto scene = scene_from_json(R"({
          "render": {"resolution": [8, 8], "spp": 512, "max_depth": 1, "seed": )" +
                                     std::to_string(k) + R"(, "filter": {"type": "box"}},
          "camera": {"eye": [0, 50, 0], "target": [0, 0, 0], "up": [0, 0, -1], "fov": 1},
          "objects": [{"name": "slab", "medium": {"type": "homogeneous", "density": 1.5, "albedo": [0.9, 0.6, 0.3]},
                       "transform": [{"scale": [20, 0.5, 20]}, {"translate": [0, 0.5, 0]}]}],
          "lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": 3}]
        })");
        const Image img = render_image(*scene);
        for (int c = 0; c < 3; ++c) {
            double s = 0;
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) s += img.at(x, y, c);
            means[size_t(c)].push_back(s / (img.width * img.height));
        }
    }
    for (int c = 0; c < 3; ++c) {
        const double expected = albedo[c] * E / (8 * M_PI) * (1 - std::exp(-2 * sigma_t * d));
        const MeanError m = mean_error(means[size_t(c)]);
        // The camera's rays are within half a degree of vertical: a path-length error < 4e-5.
        EXPECT_NEAR(m.mean, expected, 4.5 * m.stderr_ + 1e-4 * expected) << "channel " << c;
        EXPECT_LT(m.stderr_, 0.005 * expected);
    }
}

// Single scattering of a point light inside a homogeneous medium, seen along a ray that passes
// 0.3 units from it: L = integral sigma_s T(t) / (4 pi) I exp(-sigma_t r) / r^2 dt, r the
// distance from the ray's point to the light, by quadrature (no estimator involved). Both light
// samplers of media (docs/estimator.md §3.0) must converge to it, and equiangular sampling must
// tame the 1/r^2 peak that distance sampling meets only by chance.
struct PointLightInMedium {
    double mean[3] = {}, stderr_[3] = {}, variance = 0; // variance: per pixel, mean over RGB
};

PointLightInMedium render_point_light_in_medium(const std::string& sampling) {
    const int kSeedsHere = 8;
    std::vector<std::vector<double>> means(3);
    std::vector<Image> images;
    for (int k = 0; k < kSeedsHere; ++k) {
        auto scene = scene_from_json(R"({
          "render": {"resolution": [8, 8], "spp": 64, "max_depth": 1, "seed": )" +
                                     std::to_string(k) + R"(, "filter": {"type": "box"},
                     "medium_light_sampling": ")" +
                                     sampling + R"("},
          "camera": {"eye": [0, 0, 1], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 0.5},
          "objects": [{"name": "fog", "medium": {"type": "homogeneous", "density": 0.5, "albedo": [0.8, 0.5, 0.2]},
                       "transform": {"scale": 10}}],
          "lights": [{"type": "point", "position": [0, 0.3, 0], "intensity": 2}]
        })");
        images.push_back(render_image(*scene));
        const Image& img = images.back();
        for (int c = 0; c < 3; ++c) {
            double s = 0;
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) s += img.at(x, y, c);
            means[size_t(c)].push_back(s / (img.width * img.height));
        }
    }
    PointLightInMedium r;
    for (int c = 0; c < 3; ++c) {
        const MeanError m = mean_error(means[size_t(c)]);
        r.mean[c] = m.mean, r.stderr_[c] = m.stderr_;
    }
    r.variance = per_pixel_variance(images);
    return r;
}

TEST(SingleScattering, PointLightInAHomogeneousMediumByEitherLightSampler) {
    const double sigma_t = 0.5, intensity = 2, h = 0.3, length = 11; // camera at z = 1, box to -10
    const double albedo[3] = {0.8, 0.5, 0.2};
    // Simpson's rule on a fine grid: the integrand is smooth, its peak 0.3 wide.
    const int n = 200000;
    double integral = 0;
    for (int i = 0; i <= n; ++i) {
        const double t = length * i / n, r2 = h * h + (1 - t) * (1 - t);
        const double f = std::exp(-sigma_t * (t + std::sqrt(r2))) / r2;
        integral += f * (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2));
    }
    integral *= length / n / 3 * sigma_t * intensity / (4 * M_PI);
    const PointLightInMedium distance = render_point_light_in_medium("distance");
    const PointLightInMedium equiangular = render_point_light_in_medium("equiangular");
    for (int c = 0; c < 3; ++c) {
        const double expected = albedo[c] * integral;
        EXPECT_NEAR(distance.mean[c], expected, 4.5 * distance.stderr_[c] + 2e-3 * expected)
            << "distance sampling, channel " << c;
        EXPECT_NEAR(equiangular.mean[c], expected, 4.5 * equiangular.stderr_[c] + 2e-3 * expected)
            << "equiangular sampling, channel " << c;
        EXPECT_LT(equiangular.stderr_[c], 0.01 * expected);
    }
    std::printf("point light in fog: expected %g (red); variance per pixel: distance %g, "
                "equiangular %g\n",
                albedo[0] * integral, distance.variance, equiangular.variance);
    EXPECT_LT(equiangular.variance, 0.25 * distance.variance);
}

// A lamp (an area light, then the environment) seen through a purely absorbing homogeneous slab
// of optical depth 2 sigma: every pixel is L_e exp(-2 sigma). Distance sampling gets it on
// average, as all or nothing per sample; with the exact transmittance taken at the end of the
// segment (docs/estimator.md §3.0) every sample gets it.
TEST(SingleScattering, EmittersSeenThroughAHomogeneousMediumGetItsTransmittance) {
    const double sigma = 0.6, expected = 3 * std::exp(-2 * sigma);
    for (const char* emitter : {"quad", "environment"}) {
        for (const char* sampling : {"distance", "equiangular"}) {
            std::vector<double> means;
            double variance = 0;
            for (int k = 0; k < 6; ++k) {
                const std::string lamp =
                    std::string(emitter) == "quad"
                        ? R"(, {"name": "lamp", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": 3},
                            "transform": [{"scale": 4}, {"translate": [0, 0, -2]}]}], "lights": [)"
                        : R"(], "lights": [{"type": "environment", "radiance": 3})";
                auto scene = scene_from_json(R"({
                  "render": {"resolution": [8, 8], "spp": 16, "max_depth": 4, "seed": )" +
                                             std::to_string(k) + R"(, "filter": {"type": "box"},
                             "medium_light_sampling": ")" +
                                             sampling + R"("},
                  "camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 2},
                  "objects": [{"name": "slab", "medium": {"type": "homogeneous", "density": 0.6, "albedo": 0},
                               "transform": {"scale": [5, 5, 1]}})" +
                                             lamp + "]}");
                const Image img = render_image(*scene);
                double s = 0, s2 = 0;
                for (int y = 0; y < img.height; ++y)
                    for (int x = 0; x < img.width; ++x) {
                        s += img.at(x, y, 1);
                        s2 += img.at(x, y, 1) * img.at(x, y, 1);
                    }
                const double n = img.width * img.height;
                means.push_back(s / n);
                variance += (s2 / n - (s / n) * (s / n)) / 6;
            }
            const MeanError m = mean_error(means);
            // Rays within a degree of the axis: their path through the slab is 1.0002x as long.
            EXPECT_NEAR(m.mean, expected, 4.5 * m.stderr_ + 1e-3 * expected)
                << emitter << ", " << sampling;
            if (std::string(sampling) == "equiangular")
                EXPECT_LT(variance, 1e-6 * expected * expected) << emitter;
            else
                EXPECT_GT(variance, 0.01 * expected * expected) << emitter;
        }
    }
}

} // namespace
} // namespace umbra::test
