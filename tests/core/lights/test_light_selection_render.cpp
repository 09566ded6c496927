// Light selection inside the path's estimator, against references that do not trust it: a
// diffuse floor under 24 small area lights at max_depth 1, whose radiance is Lambert's closed form
// for each polygon's irradiance, rendered with every selection strategy (the light tree is what
// "auto" picks from 16 lights on); and the 64-light bench scene rendered with the tree, by power
// and uniformly, which must agree with one another within their noise. A wrong selection
// probability in the path's next-event estimate or its MIS weights biases all of these.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

constexpr int kW = 40, kH = 40;
constexpr float kAlbedo = 0.5f, kHeight = 1.6f;

struct Lamp {
    float x, z, half; // a square of side 2 half at (x, kHeight, z), facing down
    Rgb radiance;
};

// 24 lamps on a jittered 6 x 4 grid, all at one height (none shadows another), of sizes and
// radiances spread over an order of magnitude (what the tree's importance sorts out).
std::vector<Lamp> lamps() {
    std::vector<Lamp> out;
    Pcg32 rng(7, 3);
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 4; ++j) {
            Lamp l;
            l.x = -2.5f + float(i) + 0.3f * (rng.uniform() - 0.5f);
            l.z = -1.5f + float(j) + 0.3f * (rng.uniform() - 0.5f);
            l.half = 0.04f + 0.12f * rng.uniform();
            const float k = 2 + 30 * rng.uniform() * rng.uniform();
            l.radiance = Rgb(k, k * (0.6f + 0.4f * rng.uniform()), k * 0.8f);
            out.push_back(l);
        }
    return out;
}

std::string floor_scene(const std::string& selection, int seed, int spp) {
    std::ostringstream s;
    s << R"({"render": {"resolution": [)" << kW << ", " << kH << R"(], "spp": )" << spp
      << R"(, "max_depth": 1, "seed": )" << seed << R"(, "light_selection": ")" << selection
      << R"(", "filter": {"type": "box", "radius": 0.5}},
      "camera": {"eye": [0, 5, 0.01], "target": [0, 0, 0], "fov": 60},
      "objects": [{"name": "floor", "shape": {"type": "quad"},
                   "material": {"type": "diffuse", "albedo": )"
      << kAlbedo << R"(},
                   "transform": [{"scale": 4}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]})";
    int i = 0;
    for (const Lamp& l : lamps())
        s << R"(, {"name": "lamp)" << i++
          << R"(", "shape": {"type": "quad"}, "visible_to_camera": false,
                   "material": {"type": "emission", "radiance": [)"
          << l.radiance[0] << ", " << l.radiance[1] << ", " << l.radiance[2] << R"(]},
                   "transform": [{"scale": )"
          << l.half << R"(}, {"rotate": {"axis": [1, 0, 0], "angle": 90}},
                                 {"translate": [)"
          << l.x << ", " << kHeight << ", " << l.z << "]}]}";
    s << "]}";
    return s.str();
}

// Irradiance at x (normal +y) from a polygon of uniform radiance 1 (Lambert's formula: half the
// sum over its edges of the angle each subtends times the cosine of its plane's normal to n).
double polygon_irradiance(const Vec3& x, const std::vector<Vec3>& poly) {
    double sum = 0;
    for (size_t k = 0; k < poly.size(); ++k) {
        const Vec3 a = normalize(poly[k] - x), b = normalize(poly[(k + 1) % poly.size()] - x);
        const double theta = std::acos(std::clamp(double(dot(a, b)), -1.0, 1.0));
        const Vec3 g = cross(a, b);
        const double len = length(g);
        if (len > 0) sum += theta * double(g.y) / len;
    }
    return 0.5 * std::fabs(sum);
}

// The floor's radiance at x: albedo / pi times every lamp's irradiance.
Rgb floor_radiance(const Vec3& x) {
    Rgb out(0.0f);
    for (const Lamp& l : lamps()) {
        const std::vector<Vec3> poly = {{l.x - l.half, kHeight, l.z - l.half},
                                        {l.x + l.half, kHeight, l.z - l.half},
                                        {l.x + l.half, kHeight, l.z + l.half},
                                        {l.x - l.half, kHeight, l.z + l.half}};
        out += l.radiance * float(polygon_irradiance(x, poly));
    }
    return out * (kAlbedo / kPi);
}

// Red, green and blue over 8 x 8 blocks: each strategy's renders over seeds against the closed
// form, as the summed squared mean differences over their summed variances (near 1 unbiased).
double against_closed_form(const std::string& selection) {
    auto scene = scene_from_json(floor_scene(selection, 1, 1));
    const Camera& cam = scene->camera;
    // The reference: each pixel's radiance averaged over an 8 x 8 grid of film points (the box
    // filter's footprint is the pixel), where each camera ray meets the floor.
    std::vector<Rgb> ref(size_t(kW) * kH, Rgb(0.0f));
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            Rgb sum(0.0f);
            for (int j = 0; j < 8; ++j)
                for (int i = 0; i < 8; ++i) {
                    const Ray r = cam.generate_ray(float(x) + (float(i) + 0.5f) / 8,
                                                   float(y) + (float(j) + 0.5f) / 8, {0, 0});
                    const float t = -r.o.y / r.d.y;
                    sum += floor_radiance(r.o + r.d * t);
                }
            ref[size_t(y) * kW + size_t(x)] = sum / 64.0f;
        }
    constexpr int kSeeds = 6, kSpp = 64;
    std::vector<Image> renders;
    for (int seed = 1; seed <= kSeeds; ++seed)
        renders.push_back(render_image(*scene_from_json(floor_scene(selection, seed, kSpp))));
    double d2 = 0, var = 0;
    for (int c = 0; c < 3; ++c)
        for (int by = 0; by < kH; by += 8)
            for (int bx = 0; bx < kW; bx += 8) {
                double want = 0;
                std::vector<double> got;
                for (int y = by; y < by + 8; ++y)
                    for (int x = bx; x < bx + 8; ++x)
                        want += ref[size_t(y) * kW + size_t(x)][c] / 64;
                for (const Image& img : renders) {
                    double v = 0;
                    for (int y = by; y < by + 8; ++y)
                        for (int x = bx; x < bx + 8; ++x) v += img.at(x, y, c) / 64;
                    got.push_back(v - want);
                }
                const MeanError me = mean_error(got);
                d2 += me.mean * me.mean;
                var += me.stderr_ * me.stderr_;
            }
    return d2 / var;
}

// Measured: 0.6 to 1.6 over the strategies and seeds; 2.5 is the bound (75 blocks x channels, a
// 5% bias of one lamp's share is some 40).
TEST(LightSelectionRender, ADiffuseFloorUnderManyLampsIsLambertsClosedFormWithTheTree) {
    EXPECT_LT(against_closed_form("auto"), 2.5) << "auto: the tree from 16 lights on";
    EXPECT_LT(against_closed_form("tree"), 2.5);
}

TEST(LightSelectionRender, ADiffuseFloorUnderManyLampsIsLambertsClosedFormWithEveryStrategy) {
    for (const char* s : {"power", "uniform", "all"}) EXPECT_LT(against_closed_form(s), 2.5) << s;
}

// The 64-light bench scene (bench/scenes/many-lights.json: coloured lamps of many sizes over a
// floor with boxes, four bounces) at 32 x 32, rendered with the tree, by power and uniformly:
// every pair agrees within the noise of their difference, in 8 x 8 blocks of each channel.
TEST(LightSelectionRender, TheManyLightsSceneIsTheSameWithTreePowerAndUniformSelection) {
    const std::string text =
        read_text_file(std::string(UMBRA_SOURCE_DIR) + "/bench/scenes/many-lights.json");
    auto render_with = [&](const std::string& selection, int seed) {
        nlohmann::json doc = nlohmann::json::parse(text);
        doc["render"]["resolution"] = {32, 32};
        doc["render"]["spp"] = 96;
        doc["render"]["seed"] = seed;
        doc["render"]["light_selection"] = selection;
        return render_image(*scene_from_json(doc.dump()));
    };
    constexpr int kSeeds = 5;
    std::map<std::string, std::vector<Image>> by;
    for (const char* s : {"tree", "power", "uniform"})
        for (int seed = 1; seed <= kSeeds; ++seed) by[s].push_back(render_with(s, seed));
    auto blocks = [](const Image& img, int c, int bx, int by) {
        double v = 0;
        for (int y = by; y < by + 8; ++y)
            for (int x = bx; x < bx + 8; ++x) v += img.at(x, y, c) / 64;
        return v;
    };
    for (const auto& [a, b] : {std::pair<std::string, std::string>{"tree", "power"},
                               {"tree", "uniform"},
                               {"power", "uniform"}}) {
        double d2 = 0, var = 0;
        for (int c = 0; c < 3; ++c)
            for (int by_ = 0; by_ < 32; by_ += 8)
                for (int bx = 0; bx < 32; bx += 8) {
                    std::vector<double> va, vb;
                    for (int k = 0; k < kSeeds; ++k) {
                        va.push_back(blocks(by[a][size_t(k)], c, bx, by_));
                        vb.push_back(blocks(by[b][size_t(k)], c, bx, by_));
                    }
                    const MeanError ma = mean_error(va), mb = mean_error(vb);
                    d2 += (ma.mean - mb.mean) * (ma.mean - mb.mean);
                    var += ma.stderr_ * ma.stderr_ + mb.stderr_ * mb.stderr_;
                }
        std::printf("%s against %s: %.2f\n", a.c_str(), b.c_str(), d2 / var);
        EXPECT_LT(d2 / var, 2.5) << a << " against " << b;
    }
}

} // namespace
} // namespace umbra::test
