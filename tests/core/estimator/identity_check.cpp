#include "tests/core/estimator/identity_check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/render/frame_output.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

struct Crop {
    int x0 = -1, y0 = 0, x1 = 0, y1 = 0; // x0 < 0: the whole frame
};

Image render_with(const std::string& json, const SceneEdits& edits, uint64_t seed, int spp,
                  const Crop& crop = {}) {
    auto scene = load_scene_from_string(json, "identity.json", ".", edits);
    scene->settings.seed = seed;
    if (spp > 0) scene->settings.spp = spp;
    if (crop.x0 >= 0) {
        Camera& c = scene->camera;
        c.crop_x0 = crop.x0, c.crop_y0 = crop.y0, c.crop_x1 = crop.x1, c.crop_y1 = crop.y1;
    }
    return render_image(*scene, 2, 16);
}

double luminance(const Image& img, int x, int y, int ch) {
    return img.at(x, y, ch) + img.at(x, y, ch + 1) + img.at(x, y, ch + 2);
}

} // namespace

SceneEdits removed(std::vector<std::string> remove, std::vector<std::string> black) {
    SceneEdits e;
    e.remove = std::move(remove);
    e.black = std::move(black);
    return e;
}

std::vector<IdentityTerm> inclusion_exclusion(const std::vector<std::string>& layer) {
    std::vector<IdentityTerm> terms;
    const size_t n = layer.size();
    for (uint32_t d = 0; d < (1u << n); ++d) {
        std::vector<std::string> rem, blk;
        for (size_t i = 0; i < n; ++i) (d >> i & 1 ? blk : rem).push_back(layer[i]);
        terms.push_back({std::popcount(d) % 2 ? -1.0 : 1.0, removed(rem, blk)});
    }
    return terms;
}

int layer_channel(const Scene& scene, const std::string& names, const std::string& split) {
    for (int i = 1; i <= scene.layer_layout.num_layers(); ++i) {
        if (layer_caster_list(scene, scene.layer_layout.mask(i)) != names) continue;
        const int sp = scene.layer_layout.split(i);
        const std::string sn = sp < int(scene.split_names.size()) ? scene.split_names[sp] : "";
        if (sn == split) return LayerLayout::channel(i);
    }
    return -1;
}

std::string identity_stage(const std::string& objects, const std::string& lights, int max_depth,
                           int spp) {
    return R"({
      "render": {"resolution": [24, 24], "spp": )" +
           std::to_string(spp) + R"(, "max_depth": )" + std::to_string(max_depth) + R"(},
      "camera": {"eye": [0, 4, 2.5], "target": [0, 0, 0], "fov": 45},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": [0.8, 0.55, 0.3]},
         "transform": [{"scale": 2}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
        {"name": "lamp", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": [7, 8, 10]},
         "transform": [{"scale": 0.5}, {"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [0.4, 2.5, -0.3]}]})" +
           objects + R"(
      ])" + (lights.empty() ? "" : ",\n      \"lights\": " + lights) +
           R"(
    })";
}

bool camera_sees_only(const Scene& scene, int x, int y, const std::string& object) {
    const int target = scene.find_object(object);
    // The pixel's samples come from camera rays anywhere in the filter's support around it.
    const float radius = scene.settings.filter_radius;
    // With the shutter open, at times over it too (media bounds cover the whole shutter).
    const int times = scene.settings.shutter.is_open() ? 9 : 1;
    for (int k = 0; k < times; ++k)
        for (int i = 0; i < 25; ++i) {
            const float dx = 0.5f + radius * (float(i % 5) / 2 - 1),
                        dy = 0.5f + radius * (float(i / 5) / 2 - 1);
            const float time = times > 1 ? float(k) / float(times - 1) : 0.0f;
            const Ray r =
                scene.camera.generate_ray(float(x) + dx, float(y) + dy, {0.5f, 0.5f}, time);
            SurfaceHit h;
            if (!scene.accel->intersect(r, 0, kInfinity, &h) || h.object != target) return false;
            if (scene.medium_set->overlapping(r, h.t)) return false;
        }
    return true;
}

void expect_identity(const std::string& json, const std::vector<std::string>& casters,
                     const std::string& layer, const std::vector<IdentityTerm>& terms,
                     const IdentityOptions& o) {
    SceneEdits layered;
    layered.override_casters = true;
    layered.casters = casters;
    auto probe = load_scene_from_string(json, "identity.json", ".", layered);
    const int ch = layer_channel(*probe, layer, o.split);
    ASSERT_GE(ch, 0) << "no layer " << layer << (o.split.empty() ? "" : " split " + o.split);

    // Regions from a pilot render of the layer with seeds no check uses.
    const Image pilot = render_with(json, layered, 77777, o.spp);
    const int w = pilot.width, h = pilot.height;
    // The pilot's layer, smoothed over 3x3 pixels so that one noisy pixel does not set the peak.
    std::vector<double> smooth(size_t(w) * h, 0.0);
    double peak = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double s = 0;
            int n = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                    if (o.pixels && !o.pixels(xx, yy)) continue;
                    s += luminance(pilot, xx, yy, ch), ++n;
                }
            const bool allowed = !o.pixels || o.pixels(x, y);
            smooth[size_t(y) * w + x] = allowed && n ? std::fabs(s / n) : 0.0;
            peak = std::max(peak, smooth[size_t(y) * w + x]);
        }
    ASSERT_GT(peak, 0) << "layer " << layer << " is black in the pilot render";
    // One region: the pixels above a quarter of the peak (a region of a few pixels measures
    // nothing steady, and splitting the layer's energy into bands only adds noise to each).
    std::vector<int> region(size_t(w) * h, -1);
    int x0 = w, y0 = h, x1 = 0, y1 = 0, count = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (smooth[size_t(y) * w + x] >= 0.25 * peak) {
                region[size_t(y) * w + x] = 0;
                x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1),
                y1 = std::max(y1, y + 1), ++count;
            }
    ASSERT_GE(count, 6) << "layer " << layer << " has energy in only " << count << " pixels";
    const int regions = 1;
    // Only the region's bounding box is rendered from here on.
    const Crop crop{x0, y0, x1, y1};

    auto region_means = [&](const Image& img, int channel) {
        std::vector<double> sum(size_t(regions) * 3, 0.0);
        std::vector<int> n(size_t(regions), 0);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const int r = region[size_t(y) * w + x];
                if (r < 0) continue;
                ++n[size_t(r)];
                for (int c = 0; c < 3; ++c) sum[size_t(r) * 3 + c] += img.at(x, y, channel + c);
            }
        for (size_t i = 0; i < sum.size(); ++i) sum[i] /= std::max(1, n[i / 3]);
        return sum;
    };

    const size_t m = size_t(regions) * 3;
    std::vector<std::vector<double>> diffs(m), layer_values(m), ref_values(m);
    for (int k = 0; k < o.seeds; ++k) {
        const std::vector<double> s =
            region_means(render_with(json, layered, 1000 + k, o.spp, crop), ch);
        std::vector<double> ref(m, 0.0);
        for (size_t t = 0; t < terms.size(); ++t) {
            SceneEdits e = terms[t].edits;
            e.override_casters = true; // references are standard renders
            const uint64_t seed = o.common_random_numbers ? 1000 + k : 2000 + 100 * t + k;
            const std::vector<double> r = region_means(render_with(json, e, seed, o.spp, crop), 0);
            for (size_t i = 0; i < m; ++i) ref[i] += terms[t].sign * r[i];
        }
        for (size_t i = 0; i < m; ++i) {
            diffs[i].push_back(s[i] - ref[i]);
            layer_values[i].push_back(s[i]);
            ref_values[i].push_back(ref[i]);
        }
    }
    int significant = 0;
    double worst_resolution = 0;
    std::ostringstream report;
    for (size_t i = 0; i < m; ++i) {
        const MeanError d = mean_error(diffs[i]), v = mean_error(layer_values[i]),
                        r = mean_error(ref_values[i]);
        const char* rgb = "RGB";
        EXPECT_NEAR(d.mean, 0.0, o.z * d.stderr_ + 1e-7)
            << "layer " << layer << " region " << i / 3 << " channel " << rgb[i % 3] << ": layer "
            << v.mean << ", reference " << r.mean << ", difference " << d.mean << " +- "
            << d.stderr_;
        // Both sides must hold a clear signal for the comparison to mean anything.
        if (std::fabs(v.mean) > 8 * v.stderr_ && std::fabs(r.mean) > 8 * r.stderr_ &&
            std::fabs(v.mean) > 1e-4)
            ++significant;
        const double res = o.z * d.stderr_ / std::max(std::fabs(v.mean), 1e-12);
        worst_resolution = std::max(worst_resolution, res);
        report << " " << i / 3 << rgb[i % 3] << "=" << res;
    }
    EXPECT_EQ(significant, int(m))
        << "layer " << layer << ": some region is too faint on one side to test anything";
    EXPECT_LE(worst_resolution, o.resolution)
        << "layer " << layer << " cannot see a bias of " << o.resolution * 100
        << "% everywhere it checks; smallest visible relative bias per region and channel:"
        << report.str();
    ::testing::Test::RecordProperty("worst_resolution", std::to_string(worst_resolution));
    std::printf("[identity] layer %s: %d region(s), smallest visible bias per region/channel:%s\n",
                layer.c_str(), regions, report.str().c_str());
}

} // namespace umbra::test
