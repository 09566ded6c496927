// The reference identities (docs/estimator.md §8) for every kind of light and caster: constant
// and image environments, OpenVDB and mesh-bounded media, glass, two-sided and non-convex
// emitters as casters, the smallest maximum depths, splits by light; each once with the sensor
// measure and once with the floor as the only catcher (checked on the pixels whose camera rays
// meet the floor first, where both measures agree). Method: tests/core/estimator/identity_check.h.
#include <gtest/gtest.h>

#include <cmath>
#include <openvdb/openvdb.h>

#include "core/io/exr_io.h"
#include "core/scene/scene_loader.h"
#include "tests/core/estimator/identity_check.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

using nlohmann::json;

const std::string kBlock = R"(,
        {"name": "block", "shape": {"type": "box"}, "material": {"type": "diffuse", "albedo": [0.3, 0.6, 0.5]},
         "transform": [{"scale": [0.3, 0.2, 0.3]}, {"translate": [0, 0.8, 0]}]})";
const std::string kFog = R"(,
        {"name": "fog", "medium": {"type": "homogeneous", "density": 2.5, "albedo": [0.8, 0.6, 0.4], "g": 0.3},
         "transform": [{"scale": [0.45, 0.3, 0.45]}, {"translate": [-0.3, 0.9, 0.1]}]})";

// A lat-long sky: a blue gradient and a small warm sun, so that importance sampling matters.
std::string write_sky(const std::string& dir) {
    Image img;
    img.width = 64, img.height = 32;
    img.channel_names = {"R", "G", "B", "A"};
    img.data.assign(size_t(img.width) * img.height * 4, 1.0f);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            float* p = &img.data[(size_t(y) * img.width + x) * 4];
            const float up = 1.0f - float(y) / img.height;
            p[0] = 0.2f + 0.3f * up, p[1] = 0.3f + 0.4f * up, p[2] = 0.5f + 0.6f * up;
            if (std::abs(x - 40) <= 1 && std::abs(y - 6) <= 1) p[0] = 400, p[1] = 300, p[2] = 180;
        }
    const std::string path = dir + "/sky.exr";
    write_exr(path, {{"rgba", &img, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, {}}});
    return path;
}

// The noisy density ball of the smoke casters: r in voxels / 12 (0 at the centre), and the
// noise at voxel (i, j, k); the density is scale (1 - r) noise inside r < 1.
double ball_noise(int i, int j, int k) {
    return 0.5 + 0.5 * std::sin(0.9 * i) * std::cos(0.7 * j + 0.3 * k);
}
double ball_radius(int i, int j, int k) {
    return std::sqrt(double(i * i + j * j + k * k)) / 12;
}

std::string write_grids(const std::string& path, openvdb::GridPtrVec grids) {
    openvdb::io::File f(path);
    f.write(grids);
    f.close();
    return path;
}

// A ball of noisy density, as an OpenVDB file: a heterogeneous caster.
std::string write_smoke(const std::string& dir) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    auto acc = grid->getAccessor();
    for (int i = -12; i <= 12; ++i)
        for (int j = -12; j <= 12; ++j)
            for (int k = -12; k <= 12; ++k) {
                const double r = ball_radius(i, j, k);
                if (r <= 1)
                    acc.setValue(openvdb::Coord(i, j, k), float(6 * (1 - r) * ball_noise(i, j, k)));
            }
    grid->setName("density");
    return write_grids(dir + "/smoke.vdb", {grid});
}

// The same smoke ball with a "flame" grid in its core: an emissive heterogeneous caster.
std::string write_fire(const std::string& dir) {
    openvdb::initialize();
    auto density = openvdb::FloatGrid::create(0.0f), flame = openvdb::FloatGrid::create(0.0f);
    for (auto* g : {&density, &flame})
        (*g)->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    auto d = density->getAccessor(), f = flame->getAccessor();
    for (int i = -12; i <= 12; ++i)
        for (int j = -12; j <= 12; ++j)
            for (int k = -12; k <= 12; ++k) {
                const double r = ball_radius(i, j, k);
                if (r > 1) continue;
                d.setValue(openvdb::Coord(i, j, k), float(4 * (1 - r) * ball_noise(i, j, k)));
                if (r < 0.5) f.setValue(openvdb::Coord(i, j, k), float(2 * (0.5 - r)));
            }
    density->setName("density");
    flame->setName("flame");
    return write_grids(dir + "/fire.vdb", {density, flame});
}

// The smoke ball drifting: a uniform velocity grid of (6, 3, 0) file units per second over a
// box the ball's lookups stay in, for Eulerian motion blur.
std::string write_drifting_smoke(const std::string& dir) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    vel->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    auto acc = grid->getAccessor();
    auto v = vel->getAccessor();
    for (int i = -24; i <= 24; ++i)
        for (int j = -24; j <= 24; ++j)
            for (int k = -24; k <= 24; ++k) {
                v.setValue(openvdb::Coord(i, j, k), openvdb::Vec3s(6, 3, 0));
                const double r = ball_radius(i, j, k);
                if (r <= 1)
                    acc.setValue(openvdb::Coord(i, j, k), float(6 * (1 - r) * ball_noise(i, j, k)));
            }
    grid->setName("density");
    vel->setName("velocity");
    return write_grids(dir + "/drifting_smoke.vdb", {grid, vel});
}

// The stage's document with the shutter open over [-0.5, 0.5] of frame 1.
std::string with_shutter(const std::string& doc) {
    json j = json::parse(doc);
    j["render"]["shutter"] = {-0.5, 0.5};
    j["render"]["frames"] = {1, 1};
    return j.dump();
}

// An octahedron: a closed, convex mesh that bounds a medium.
std::string write_octahedron(const std::string& dir) {
    return write_file(dir, "octahedron.obj", R"(v 1 0 0
v -1 0 0
v 0 1 0
v 0 -1 0
v 0 0 1
v 0 0 -1
f 1 3 5
f 3 2 5
f 2 4 5
f 4 1 5
f 3 1 6
f 2 3 6
f 4 2 6
f 1 4 6
)");
}

// A lamp shade: three sides of a box (a channel open at both ends and below), emitting on both
// sides, so one part of the emitter shadows light from another (non-convex).
std::string write_shade(const std::string& dir) {
    return write_file(dir, "shade.obj", R"(v -1 -1 -1
v -1 -1 1
v -1 1 1
v -1 1 -1
v 1 -1 -1
v 1 -1 1
v 1 1 1
v 1 1 -1
f 1 2 3 4
f 5 8 7 6
f 4 3 7 8
)");
}

struct Case {
    // `spp` and `spp_catchers` (per seed, 16 seeds) are what it takes for every channel to see a
    // 2% bias of the layer (measured; the test fails if it no longer can).
    Case(std::string n, std::string j, std::vector<std::string> c, std::vector<std::string> l,
         int spp_, int spp_catchers_, std::string split_ = "")
        : name(std::move(n)), json(std::move(j)), casters(std::move(c)), layer(std::move(l)),
          spp(spp_), spp_catchers(spp_catchers_), split(std::move(split_)) {}
    std::string name;
    std::string json;
    std::vector<std::string> casters;
    std::vector<std::string> layer; // casters of the layer tested
    int spp, spp_catchers;
    std::string split;
    double resolution = 0.02;
    int seeds = 16;
};

std::string shared_dir() {
    static const std::string dir = make_temp_dir("identities");
    return dir;
}

std::vector<Case> cases() {
    const std::string dir = shared_dir();
    std::vector<Case> c;
    c.push_back(
        {"ConstantEnvironment",
         identity_stage(kBlock, R"([{"type": "environment", "radiance": [0.5, 0.6, 0.8]}])"),
         {"block"},
         {"block"},
         192,
         160});
    c.push_back({"ImageEnvironment",
                 identity_stage(
                     kFog, R"([{"type": "environment", "file": ")" + write_sky(dir) +
                               R"(", "transform": {"rotate": {"axis": [0, 1, 0], "angle": 30}}}])"),
                 {"fog"},
                 {"fog"},
                 320,
                 192});
    c.push_back({"VdbCaster",
                 identity_stage(R"(,
        {"name": "smoke", "medium": {"type": "vdb", "file": ")" +
                                write_smoke(dir) + R"(", "albedo": [0.9, 0.7, 0.5]},
         "transform": [{"scale": 0.8}, {"translate": [0, 0.9, 0]}]})"),
                 {"smoke"},
                 {"smoke"},
                 256,
                 96});
    c.push_back({"MeshBoundedMediumCaster",
                 identity_stage(R"(,
        {"name": "haze", "medium": {"type": "homogeneous", "density": 3, "albedo": [0.5, 0.8, 0.6],
                                    "bounds": {"type": "mesh", "file": ")" +
                                write_octahedron(dir) + R"("}},
         "transform": [{"scale": 0.45}, {"translate": [0, 0.9, 0]}]})"),
                 {"haze"},
                 {"haze"},
                 192,
                 96});
    c.push_back({"GlassCaster",
                 identity_stage(R"(,
        {"name": "ball", "shape": {"type": "sphere", "radius": 0.35, "center": [0, 0.9, 0]},
         "material": {"type": "glass", "ior": 1.5}})"),
                 {"ball"},
                 {"ball"},
                 128,
                 96});
    // With catchers the per-seed differences of this case are far from normal (caustics
    // through the ball onto the floor): with 16 seeds one seed set gave 6 standard errors and
    // the next four sets 0.3 to 0.7, and 96 seeds from the first 0.8. 32 seeds keep the
    // t-test honest.
    c.back().seeds = 32;
    c.push_back({"TwoSidedEmissiveCaster",
                 identity_stage(R"(,
        {"name": "glow", "shape": {"type": "box"}, "material": {"type": "emission", "radiance": [4, 2, 1], "two_sided": true},
         "transform": [{"scale": [0.25, 0.15, 0.25]}, {"translate": [-0.2, 0.7, 0.2]}]})"),
                 {"glow"},
                 {"glow"},
                 384,
                 128});
    c.push_back({"NonConvexEmissiveCaster",
                 identity_stage(R"(,
        {"name": "shade", "shape": {"type": "mesh", "file": ")" +
                                write_shade(dir) + R"("},
         "material": {"type": "emission", "radiance": [1, 3, 5], "two_sided": true},
         "transform": [{"scale": [0.35, 0.2, 0.3]}, {"rotate": {"axis": [0, 1, 0], "angle": 25}}, {"translate": [0, 0.8, 0]}]})"),
                 {"shade"},
                 {"shade"},
                 224,
                 192});
    // Emission of a caster medium is removed with it (docs/estimator.md §3.1): the layer holds
    // only what the smoke blocks, never the flame's own light.
    c.push_back({"EmissiveVdbCaster",
                 identity_stage(R"(,
        {"name": "fire", "medium": {"type": "vdb", "file": ")" +
                                write_fire(dir) + R"(", "albedo": [0.8, 0.6, 0.5],
                                "emission_grid": "flame", "emission_scale": [6, 3, 1]},
         "transform": [{"scale": 0.8}, {"translate": [0, 0.9, 0]}]})"),
                 {"fire"},
                 {"fire"},
                 256,
                 128});
    // Extinction by colour: spectral MIS over the channels, in the layers as in the image.
    c.push_back({"ChromaticFogCaster",
                 identity_stage(R"(,
        {"name": "tinted", "medium": {"type": "homogeneous", "sigma_a": [0.2, 1.2, 2.5], "sigma_s": [2.4, 1.6, 0.6]},
         "transform": [{"scale": [0.45, 0.3, 0.45]}, {"translate": [-0.3, 0.9, 0.1]}]})"),
                 {"tinted"},
                 {"tinted"},
                 256,
                 128});
    // A cut-out card: half its coverage blocks, the other half of the rays pass.
    c.push_back({"AlphaCardCaster",
                 identity_stage(R"(,
        {"name": "card", "shape": {"type": "quad"}, "material": {"type": "principled", "base_color": [0.7, 0.5, 0.3], "alpha": 0.5},
         "transform": [{"scale": 0.35}, {"rotate": {"axis": [1, 0, 0], "angle": -80}}, {"translate": [0, 0.8, 0]}]})"),
                 {"card"},
                 {"card"},
                 256,
                 128});
    c.push_back(
        {"MaxDepthOne", identity_stage(kFog + kBlock, "", 1), {"fog", "block"}, {"fog"}, 1280, 96});
    c.push_back({"MaxDepthOneMutual",
                 identity_stage(kFog + kBlock, "", 1),
                 {"fog", "block"},
                 {"block", "fog"},
                 800,
                 96});
    c.push_back(
        {"MaxDepthTwo", identity_stage(kFog + kBlock, "", 2), {"fog", "block"}, {"fog"}, 1280, 96});
    // Motion blur: a block that slides and turns and a fog that drifts, within the shutter; and
    // a smoke blurred by its velocity grid. The layers are per sample like everything else.
    c.push_back({"MovingCasters",
                 with_shutter(identity_stage(R"(,
        {"name": "block", "shape": {"type": "box"}, "material": {"type": "diffuse", "albedo": [0.3, 0.6, 0.5]},
         "transform": {"keyframes": [
           {"frame": 0, "value": [{"scale": [0.3, 0.2, 0.3]}, {"rotate": {"axis": [0, 1, 0], "angle": 0}}, {"translate": [-0.4, 0.8, 0]}]},
           {"frame": 2, "value": [{"scale": [0.3, 0.2, 0.3]}, {"rotate": {"axis": [0, 1, 0], "angle": 60}}, {"translate": [0.4, 0.8, 0]}]}]}},
        {"name": "fog", "medium": {"type": "homogeneous", "density": 2.5, "albedo": [0.8, 0.6, 0.4], "g": 0.3},
         "transform": {"keyframes": [
           {"frame": 0, "value": [{"scale": [0.45, 0.3, 0.45]}, {"translate": [-0.3, 0.9, -0.3]}]},
           {"frame": 2, "value": [{"scale": [0.45, 0.3, 0.45]}, {"translate": [-0.3, 0.9, 0.5]}]}]}})")),
                 {"fog", "block"},
                 {"block", "fog"},
                 800,
                 192});
    c.push_back(
        {"VelocityBlurredVdbCaster",
         with_shutter(identity_stage(R"(,
        {"name": "smoke", "medium": {"type": "vdb", "file": ")" +
                                     write_drifting_smoke(dir) + R"(", "albedo": [0.9, 0.7, 0.5],
                                     "velocity_grid": "velocity"},
         "transform": [{"scale": 0.8}, {"translate": [0, 0.9, 0]}]})")),
         {"smoke"},
         {"smoke"},
         256,
         384});
    // Instanced casters (docs/scene-format.md, "Instances"): every instance of an object casts
    // as that one object, so its layer is the scene with and without all of them.
    const std::string instanced = R"(,
        {"name": "blocks", "shape": {"type": "box"}, "material": {"type": "diffuse", "albedo": [0.3, 0.6, 0.5]},
         "transform": {"scale": [0.15, 0.1, 0.15]},
         "instances": [{"translate": [-0.4, 0.7, 0]},
                       [{"scale": [1, 2, 0.5]}, {"rotate": {"axis": [0, 1, 1], "angle": 40}}, {"translate": [0.3, 0.9, 0.2]}]]},
        {"name": "smoke", "medium": {"type": "vdb", "file": ")" +
                                  write_smoke(dir) + R"(", "albedo": [0.9, 0.7, 0.5]},
         "transform": {"scale": 0.5},
         "instances": [{"translate": [0.3, 1.0, -0.3]}, [{"scale": [1.2, 0.8, 1]}, {"translate": [-0.4, 0.8, 0]}]]})";
    c.push_back({"InstancedMeshCaster",
                 identity_stage(instanced),
                 {"blocks", "smoke"},
                 {"blocks"},
                 256,
                 96});
    c.push_back({"InstancedMediumCaster",
                 identity_stage(instanced),
                 {"blocks", "smoke"},
                 {"smoke"},
                 768,
                 512});
    {
        // Two lamps, split by light: each split of the block's layer is the identity with the
        // other lamp dark (black keeps its geometry and removes its emission).
        json doc = json::parse(identity_stage(kBlock + R"(,
        {"name": "lamp2", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": [9, 5, 3]},
         "transform": [{"scale": 0.4}, {"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [-0.6, 2.2, 0.4]}]})"));
        doc["shadow_layers"] = {{"split", {"light"}}};
        c.push_back({"SplitByLight", doc.dump(), {"block"}, {"block"}, 256, 448, "lamp2"});
    }
    return c;
}

const Case& find_case(const std::string& name) {
    static const std::vector<Case> all = cases();
    for (const Case& c : all)
        if (c.name == name) return c;
    throw std::runtime_error("no identity case " + name);
}

// The terms of the identity, with any other split light made dark.
std::vector<IdentityTerm> terms_for(const Case& c) {
    std::vector<IdentityTerm> t = inclusion_exclusion(c.layer);
    if (!c.split.empty())
        for (IdentityTerm& term : t)
            term.edits.black.push_back(c.split == "lamp2" ? "lamp" : "lamp2");
    return t;
}

std::string layer_name(std::vector<std::string> names) {
    std::sort(names.begin(), names.end());
    std::string s;
    for (const std::string& n : names) s += (s.empty() ? "" : ",") + n;
    return s;
}

// `events`: shadow_layers.caster_events, empty for the default (docs/estimator.md §2.2).
void check_identity(const std::string& name, bool with_catchers, const std::string& events) {
    const Case& c = find_case(name);
    IdentityOptions o;
    o.spp = with_catchers ? c.spp_catchers : c.spp;
    o.seeds = c.seeds;
    o.split = c.split;
    o.resolution = c.resolution;
    std::string doc = c.json;
    if (!events.empty()) {
        json j = json::parse(doc);
        j["shadow_layers"]["caster_events"] = events;
        doc = j.dump();
    }
    std::unique_ptr<Scene> scene;
    if (with_catchers) {
        json j = json::parse(doc);
        j["shadow_layers"]["catchers"] = {"floor"};
        doc = j.dump();
        SceneEdits e;
        e.override_casters = true;
        e.casters = c.casters;
        scene = load_scene_from_string(doc, "identity.json", ".", e);
        const Scene* s = scene.get();
        o.pixels = [s](int x, int y) { return camera_sees_only(*s, x, y, "floor"); };
    }
    expect_identity(doc, c.casters, layer_name(c.layer), terms_for(c), o);
}

class Identity : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(Identity, LayerEqualsInclusionExclusionOfStandardRenders) {
    check_identity(std::get<0>(GetParam()), std::get<1>(GetParam()), "");
}

// The strategies "auto" does not use on a kind of caster: splitting at surfaces, light first in
// media, and the paper's plain choice, on the cases that exercise them (mutual shadows, emitting
// and chromatic casters, glass, cut-outs, motion, instances).
class IdentityCasterEvents
    : public ::testing::TestWithParam<std::tuple<std::string, bool, std::string>> {};

TEST_P(IdentityCasterEvents, LayerEqualsInclusionExclusionOfStandardRenders) {
    check_identity(std::get<0>(GetParam()), std::get<1>(GetParam()), std::get<2>(GetParam()));
}

std::string case_name(const ::testing::TestParamInfo<std::tuple<std::string, bool>>& info) {
    return std::get<0>(info.param) + (std::get<1>(info.param) ? "WithCatchers" : "");
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, Identity,
    ::testing::Combine(::testing::Values("ConstantEnvironment", "ImageEnvironment", "VdbCaster",
                                         "MeshBoundedMediumCaster", "GlassCaster",
                                         "TwoSidedEmissiveCaster", "NonConvexEmissiveCaster",
                                         "EmissiveVdbCaster", "ChromaticFogCaster",
                                         "AlphaCardCaster", "MaxDepthOne", "MaxDepthOneMutual",
                                         "MaxDepthTwo", "SplitByLight", "MovingCasters",
                                         "VelocityBlurredVdbCaster", "InstancedMeshCaster",
                                         "InstancedMediumCaster"),
                       ::testing::Bool()),
    case_name);

INSTANTIATE_TEST_SUITE_P(
    Kinds, IdentityCasterEvents,
    ::testing::Values(std::make_tuple("GlassCaster", false, "split"),
                      std::make_tuple("TwoSidedEmissiveCaster", true, "split"),
                      std::make_tuple("MaxDepthOneMutual", false, "split"),
                      std::make_tuple("AlphaCardCaster", false, "split"),
                      std::make_tuple("InstancedMeshCaster", false, "split"),
                      std::make_tuple("VdbCaster", false, "light_first"),
                      std::make_tuple("VdbCaster", true, "light_first"),
                      std::make_tuple("EmissiveVdbCaster", false, "light_first"),
                      std::make_tuple("ChromaticFogCaster", false, "light_first"),
                      std::make_tuple("VelocityBlurredVdbCaster", false, "light_first"),
                      std::make_tuple("MovingCasters", true, "light_first"),
                      std::make_tuple("VdbCaster", false, "choose"),
                      std::make_tuple("GlassCaster", true, "choose"),
                      std::make_tuple("MaxDepthTwo", false, "choose")),
    [](const ::testing::TestParamInfo<std::tuple<std::string, bool, std::string>>& info) {
        std::string events = std::get<2>(info.param);
        events.erase(std::remove(events.begin(), events.end(), '_'), events.end());
        return std::get<0>(info.param) + (std::get<1>(info.param) ? "WithCatchers" : "") + events;
    });

} // namespace
} // namespace umbra::test
