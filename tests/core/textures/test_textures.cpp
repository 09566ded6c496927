// Image textures (OpenImageIO) as a shot uses them: a two-colour texture on a floor lit straight
// down gives each half its albedo, with 8-bit files decoded from sRGB and float files read as
// linear; the texture coordinates of every shape follow the documented conventions; and bad
// texture input is a scene error naming the JSON path and the file.
#include <cmath>
#include <fstream>
#include <gtest/gtest.h>

#include "core/scene/shading_point.h"
#include "core/scene/json_node.h"
#include "core/textures/texture_cache.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

// A w x h image whose left half is `left` and right half `right` (grey), in `format`.
void write_halves(const std::string& path, int w, int h, float left, float right,
                  PixelFormat format) {
    std::vector<float> px(size_t(w) * h * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) px[(size_t(y) * w + x) * 3 + c] = x < w / 2 ? left : right;
    write_image(path, w, h, 3, px, format);
}

// A floor (quad scaled 2: it fills the view) seen from straight above, lit straight down with
// irradiance pi, one bounce: each pixel shows its albedo.
std::string floor_scene(const std::string& albedo) {
    return R"({
      "render": {"resolution": [64, 64], "spp": 4, "max_depth": 1, "filter": {"type": "box"}},
      "camera": {"eye": [0, 3, 0.001], "target": [0, 0, 0], "up": [0, 0, -1], "fov": 60},
      "objects": [{"name": "floor", "shape": {"type": "quad"},
                   "transform": [{"scale": 2}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}],
                   "material": {"type": "diffuse", "albedo": )" +
           albedo + R"(}}],
      "lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": 3.14159265}]})";
}

// Mean green of the image's columns [x0, x1).
double column_mean(const Image& img, int x0, int x1) {
    double s = 0;
    int n = 0;
    for (int y = 4; y < img.height - 4; ++y)
        for (int x = x0; x < x1; ++x) s += img.at(x, y, 1), ++n;
    return s / n;
}

double srgb_decode(double c) {
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

TEST(Textures, AnEightBitTextureIsDecodedFromSrgbAndEachHalfShowsItsAlbedo) {
    const std::string dir = make_temp_dir("tex_png");
    write_halves(dir + "/halves.png", 64, 64, 200 / 255.0f, 50 / 255.0f, PixelFormat::U8);
    const Image img =
        render_image(*scene_from_json(floor_scene(R"({"texture": "halves.png"})"), dir));
    const double left = column_mean(img, 4, 26), right = column_mean(img, 38, 60);
    // 200/255 and 50/255 in sRGB are 0.578 and 0.0319 linear: a ratio of 18, not 4.
    EXPECT_NEAR(left, srgb_decode(200 / 255.0), 0.01 * srgb_decode(200 / 255.0));
    EXPECT_NEAR(right, srgb_decode(50 / 255.0), 0.01 * srgb_decode(50 / 255.0));
    EXPECT_NEAR(left / right, srgb_decode(200 / 255.0) / srgb_decode(50 / 255.0), 0.3);

    // The same file declared linear: the stored numbers themselves.
    const Image lin = render_image(
        *scene_from_json(floor_scene(R"({"texture": "halves.png", "colorspace": "linear"})"), dir));
    EXPECT_NEAR(column_mean(lin, 4, 26) / column_mean(lin, 38, 60), 4.0, 0.04);
}

TEST(Textures, AFloatTextureIsLinearAndScaleMultipliesIt) {
    const std::string dir = make_temp_dir("tex_exr");
    write_halves(dir + "/halves.exr", 32, 32, 0.6f, 0.2f, PixelFormat::Half);
    const Image img = render_image(
        *scene_from_json(floor_scene(R"({"texture": "halves.exr", "scale": [1, 0.5, 1]})"), dir));
    EXPECT_NEAR(column_mean(img, 4, 26), 0.3, 0.003);
    EXPECT_NEAR(column_mean(img, 38, 60), 0.1, 0.001);
    EXPECT_NEAR(img.at(10, 30, 0), 0.6, 0.006); // red is not scaled
}

TEST(Textures, AUvTransformRotatesTheTexture) {
    const std::string dir = make_temp_dir("tex_rot");
    write_halves(dir + "/halves.exr", 32, 32, 0.6f, 0.2f, PixelFormat::Half);
    // Turned a quarter counter-clockwise about the origin of (u, v) and moved back into [0, 1]:
    // (u, v) reads the texture at (1 - v, u), so its left half (< 0.5) covers v > 0.5, the far
    // half of the floor, which the camera shows at the top of the image.
    const Image img = render_image(*scene_from_json(
        floor_scene(
            R"({"texture": "halves.exr", "uv_transform": {"rotate": 90, "offset": [1, 0]}})"),
        dir));
    double top = 0, bottom = 0;
    for (int x = 4; x < 60; ++x) top += img.at(x, 10, 1), bottom += img.at(x, 54, 1);
    EXPECT_NEAR(top / 56, 0.6, 0.01);
    EXPECT_NEAR(bottom / 56, 0.2, 0.005);
}

TEST(Textures, ANormalMapTiltsTheShadingNormalInTangentSpace) {
    const std::string dir = make_temp_dir("tex_normal");
    // A constant tangent-space normal tilted 40 degrees towards +u, stored as (n + 1) / 2.
    const float a = 40 * 3.14159265f / 180;
    const float px[3] = {(std::sin(a) + 1) / 2, 0.5f, (std::cos(a) + 1) / 2};
    std::vector<float> img(16 * 16 * 3);
    for (size_t i = 0; i < img.size(); ++i) img[i] = px[i % 3];
    write_image(dir + "/n.exr", 16, 16, 3, img, PixelFormat::Float);
    std::string json = floor_scene("0.5");
    json.replace(json.find(R"("albedo": 0.5)"), 13,
                 R"("albedo": 0.5, "normal_map": {"texture": "n.exr", "strength": STRENGTH})");
    auto with = [&](const char* strength) {
        std::string s = json;
        s.replace(s.find("STRENGTH"), 8, strength);
        return render_image(*scene_from_json(s, dir));
    };
    // Light along the geometric normal meets the bent normal at 40 degrees: L = 0.5 cos 40.
    EXPECT_NEAR(column_mean(with("1"), 4, 60), 0.5 * std::cos(a), 0.004);
    // Strength 0: flat.
    EXPECT_NEAR(column_mean(with("0"), 4, 60), 0.5, 0.004);
}

TEST(TextureCoordinates, TheQuadMapsItsCornersToTheUnitSquare) {
    auto scene = scene_from_json(R"({
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
      "objects": [{"name": "q", "shape": {"type": "quad"}, "material": {"type": "diffuse"}},
                  {"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"},
                   "transform": [{"translate": [5, 0, 0]}]},
                  {"name": "s", "shape": {"type": "sphere"}, "material": {"type": "diffuse"},
                   "transform": [{"rotate": {"axis": [0, 1, 0], "angle": 90}},
                                 {"translate": [0, 5, 0]}]}],
      "lights": [{"type": "point", "position": [0, 0, 2], "intensity": 1}]})");
    const SceneObject& q = scene->objects[0];
    ASSERT_TRUE(q.mesh->has_uvs());
    // Triangle 0 is corners (-1,-1), (1,-1), (1,1): barycentrics (u, v) pick corners 1 and 2.
    auto uv_at = [&](const SceneObject& o, uint32_t tri, float bu, float bv) {
        SurfaceHit h;
        h.primitive = tri, h.u = bu, h.v = bv, h.ng = Vec3(0, 0, 1);
        return shading_point(o, h, Vec3(0.0f), 0).tex;
    };
    EXPECT_NEAR(uv_at(q, 0, 0, 0).u, 0, 1e-6);
    EXPECT_NEAR(uv_at(q, 0, 0, 0).v, 0, 1e-6);
    EXPECT_NEAR(uv_at(q, 0, 1, 0).u, 1, 1e-6);
    EXPECT_NEAR(uv_at(q, 0, 0, 1).v, 1, 1e-6);

    // The box's top face: u follows +X and v follows -Z (upright seen from above, +Z towards
    // the viewer).
    const SceneObject& b = scene->objects[1];
    bool found = false;
    for (uint32_t t = 0; t < b.mesh->triangle_count(); ++t) {
        const Vec3 p0 = b.mesh->positions[b.mesh->indices[3 * t]];
        const Vec3 p1 = b.mesh->positions[b.mesh->indices[3 * t + 1]];
        const Vec3 p2 = b.mesh->positions[b.mesh->indices[3 * t + 2]];
        if (normalize(cross(p1 - p0, p2 - p0)).y < 0.99f) continue;
        found = true;
        for (int k = 0; k < 3; ++k) {
            const Vec3 p = b.mesh->positions[b.mesh->indices[3 * t + k]];
            const Vec2 uv = b.mesh->uvs[3 * t + k];
            EXPECT_NEAR(uv.x, (p.x - 4) / 2, 1e-6) << "u follows +X";
            EXPECT_NEAR(uv.y, (1 - p.z) / 2, 1e-6) << "v follows -Z";
        }
    }
    EXPECT_TRUE(found);

    // The sphere, turned a quarter about +Y: its own +X now points along world -Z.
    const SceneObject& s = scene->objects[2];
    ASSERT_TRUE(s.is_sphere);
    auto suv = [&](Vec3 d) { return sphere_uv(s.sphere, d); };
    const float u0 = suv({0, 0, -1}).x; // on the seam: 0 or 1
    EXPECT_LT(std::min(u0, 1 - u0), 1e-5) << "u starts at the object's +X";
    EXPECT_NEAR(suv({0, 0, -1}).y, 0.5, 1e-5);
    EXPECT_NEAR(suv({0, 1, 0}).y, 1, 1e-5) << "v = 1 at the +Y pole";
    EXPECT_NEAR(suv({0, -1, 0}).y, 0, 1e-5);
    // Counter-clockwise seen from above: a quarter turn from +X (world -Z) is world -X.
    EXPECT_NEAR(suv({-1, 0, 0}).x, 0.25, 1e-5);
}

TEST(TextureCoordinates, ObjAndPlyMeshesCarryTheirs) {
    const std::string dir = make_temp_dir("tex_meshes");
    write_file(dir, "tri.obj",
               "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.1 0.2\nvt 0.9 0.2\nvt 0.1 0.8\nf 1/1 2/2 3/3\n");
    write_file(dir, "tri.ply",
               "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nproperty float s\nproperty float t\nelement face 1\n"
               "property list uchar int vertex_indices\nend_header\n"
               "0 0 0 0.1 0.2\n1 0 0 0.9 0.2\n0 1 0 0.1 0.8\n3 0 1 2\n");
    for (const char* f : {"tri.obj", "tri.ply"}) {
        const TriangleMesh m = load_mesh_file(dir + "/" + f);
        ASSERT_EQ(m.uvs.size(), 3u) << f;
        EXPECT_FLOAT_EQ(m.uvs[1].x, 0.9f) << f;
        EXPECT_FLOAT_EQ(m.uvs[2].y, 0.8f) << f;
    }
}

std::string error_of(const std::string& json, const std::string& dir) {
    try {
        scene_from_json(json, dir);
    } catch (const SceneError& e) {
        return e.what();
    }
    return "";
}

// A file without mip levels is read whole: its pixels, and its channels beyond four, are
// bounded before anything is read.
TEST(Textures, AnUnmippedFileOverThePixelLimitIsRefusedBeforeItIsRead) {
    const std::string dir = make_temp_dir("tex_unmipped");
    write_image(dir + "/rgb.tif", 40, 40, 3, std::vector<float>(40 * 40 * 3, 0.5f),
                PixelFormat::Float);
    write_image(dir + "/many.tif", 40, 40, 8, std::vector<float>(40 * 40 * 8, 0.5f),
                PixelFormat::Float);
    TextureCache& cache = TextureCache::instance();
    TextureInfo info;
    cache.set_unmipped_pixel_limit(40 * 40);
    EXPECT_NO_THROW(cache.open(dir + "/rgb.tif", &info));
    EXPECT_EQ(info.channels, 3);
    try {
        cache.open(dir + "/many.tif", &info); // 8 channels: twice the bound's 4 x 1600 values
        ADD_FAILURE() << "an 8-channel file over the bound was opened";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("many.tif: the image is 40 x 40 with 8 channels and "
                                             "no mip levels (limit 1600 pixels"),
                  std::string::npos)
            << e.what();
    }
    cache.set_unmipped_pixel_limit(39 * 40);
    EXPECT_THROW(cache.open(dir + "/rgb.tif", &info), std::runtime_error);
    // The same pixels tiled and mip-mapped by `maketx` are read level by level: not bounded.
    std::string out;
    ASSERT_EQ(run_command("maketx --tile 16 16 -o " + dir + "/rgb.tx " + dir + "/rgb.tif", &out), 0)
        << out;
    EXPECT_NO_THROW(cache.open(dir + "/rgb.tx", &info));
    cache.set_unmipped_pixel_limit(8192LL * 8192);
    EXPECT_NO_THROW(cache.open(dir + "/many.tif", &info));
}

TEST(Textures, BadTextureInputIsASceneErrorNamingThePathAndTheFile) {
    const std::string dir = make_temp_dir("tex_errors");
    write_halves(dir + "/rgb.png", 8, 8, 0.5f, 0.5f, PixelFormat::U8);
    write_file(dir, "junk.png", "this is not an image at all");
    write_file(dir, "nouv.obj", "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n");
    std::string e = error_of(floor_scene(R"({"texture": "missing.png"})"), dir);
    EXPECT_NE(e.find("objects[0].material.albedo.texture: file not found"), std::string::npos) << e;
    e = error_of(floor_scene(R"({"texture": "junk.png"})"), dir);
    EXPECT_NE(e.find("objects[0].material.albedo.texture"), std::string::npos) << e;
    EXPECT_NE(e.find("junk.png: cannot read as an image"), std::string::npos) << e;
    EXPECT_LT(e.size(), 600u);
    // A header that claims a display window of 65542 x 262145 around 64 x 64 pixels (found by
    // fuzz_texture: OIIO built mip levels of the whole window) is refused before any read.
    {
        std::ifstream in(std::string(UMBRA_SOURCE_DIR) +
                             "/tests/fuzz/corpus/texture/regression-huge-display-window",
                         std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), {});
        ASSERT_GT(bytes.size(), 100u);
        write_file(dir, "huge.exr", bytes.substr(1)); // the fuzz input's first byte is its format
        e = error_of(floor_scene(R"({"texture": "huge.exr"})"), dir);
        EXPECT_NE(e.find("huge.exr: the image is 65542 x 262145 with 3 channels; textures are "
                         "limited to 65536 x 65536"),
                  std::string::npos)
            << e;
    }
    e = error_of(floor_scene(R"({"texture": "rgb.png", "colorspace": "aces"})"), dir);
    EXPECT_NE(e.find("albedo.colorspace: unknown colour space 'aces'"), std::string::npos) << e;
    const std::string rough = R"({
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
      "objects": [{"name": "m", "shape": {"type": "mesh", "file": "nouv.obj"},
                   "material": {"type": "conductor", "roughness": ROUGH}}],
      "lights": [{"type": "point", "position": [0, 0, 2], "intensity": 1}]})";
    auto with = [&](const std::string& r) {
        std::string s = rough;
        s.replace(s.find("ROUGH"), 5, r);
        return s;
    };
    e = error_of(with(R"({"texture": "rgb.png", "channel": "a"})"), dir);
    EXPECT_NE(e.find("roughness.channel: rgb.png has 3 channels; channel 3 does not exist"),
              std::string::npos)
        << e;
    e = error_of(with(R"({"texture": "rgb.png", "channel": "g"})"), dir);
    EXPECT_NE(e.find("object 'm' has a textured material (roughness) but its mesh has no "
                     "texture coordinates"),
              std::string::npos)
        << e;
}

} // namespace
} // namespace umbra::test
