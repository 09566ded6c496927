// Instancing and curves (docs/scene-format.md, "Instances" and "Curves"), against references
// that do not trust them: instanced meshes and media against the same objects written out one
// by one; a VDB used by several objects loaded once and rendering as separate loads; curves
// against the analytic tube and ribbon (where rays hit, at what distance, with which normal) and
// a lit tube against Lambert's law across it; and the formats' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <openvdb/openvdb.h>

#include "core/geometry/accel.h"
#include "core/geometry/curves.h"
#include "core/scene/instance_file.h"
#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

// A UV sphere with vertex normals: instances must turn smooth shading normals too.
std::string write_smooth_ball(const std::string& dir) {
    std::string obj;
    const int nu = 16, nv = 8;
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
            const double x = std::sin(th) * std::cos(ph), y = std::cos(th),
                         z = std::sin(th) * std::sin(ph);
            obj += "v " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) +
                   "\nvn " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) +
                   "\n";
        }
    auto id = [&](int i, int j) { return std::to_string(j * nu + (i % nu) + 1); };
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const std::string a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1),
                              d = id(i, j + 1);
            obj += "f " + a + "//" + a + " " + c + "//" + c + " " + b + "//" + b + "\n";
            obj += "f " + a + "//" + a + " " + d + "//" + d + " " + c + "//" + c + "\n";
        }
    return write_file(dir, "ball.obj", obj);
}

std::string write_blob(const std::string& dir) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 16));
    auto acc = grid->getAccessor();
    for (int i = -8; i <= 8; ++i)
        for (int j = -8; j <= 8; ++j)
            for (int k = -8; k <= 8; ++k) {
                const double r = std::sqrt(double(i * i + j * j + k * k)) / 8;
                if (r < 1)
                    acc.setValue(openvdb::Coord(i, j, k),
                                 float(5 * (1 - r) * (0.6 + 0.4 * std::sin(0.8 * i + 0.5 * k))));
            }
    grid->setName("density");
    const std::string path = dir + "/blob.vdb";
    openvdb::io::File f(path);
    f.write({grid});
    f.close();
    return path;
}

std::string scene_with(const std::string& objects) {
    return R"({
      "render": {"resolution": [64, 48], "spp": 16, "max_depth": 4, "seed": 3},
      "camera": {"eye": [0, 1.2, 4], "target": [0, 0.5, 0], "fov": 40},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": 0.6},
         "transform": [{"rotate": {"axis": [1, 0, 0], "angle": -90}}, {"scale": 3}]})" +
           objects + R"(],
      "lights": [{"type": "directional", "direction": [-1, -2, -0.5], "irradiance": 3},
                 {"type": "environment", "radiance": [0.2, 0.25, 0.3]}]
    })";
}

// Two renders of the same scene built two ways: the same paths up to float rounding in the
// transforms, so nearly every pixel agrees closely (wrong normals or placement change most).
void expect_same_picture(const Image& a, const Image& b, double max_differing = 0.01) {
    ASSERT_EQ(a.data.size(), b.data.size());
    size_t differing = 0, pixels = size_t(a.width) * size_t(a.height);
    double sum_a = 0, sum_b = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            bool same = true;
            for (int c = 0; c < 3; ++c) {
                const float va = a.at(x, y, c), vb = b.at(x, y, c);
                sum_a += va, sum_b += vb;
                if (std::fabs(va - vb) > 1e-3f * (1 + std::fabs(va))) same = false;
            }
            if (!same) ++differing;
        }
    EXPECT_LE(double(differing), max_differing * double(pixels))
        << differing << " of " << pixels << " pixels differ";
    EXPECT_NEAR(sum_a, sum_b, 1e-3 * sum_a);
    EXPECT_GT(sum_a, 0);
}

// Instance k of the three below: its transform steps, applied after the object's own.
const char* kPlacements[3] = {
    R"({"translate": [-0.9, 0.3, 0]})",
    R"([{"scale": [1, 1.8, 0.6]}, {"rotate": {"axis": [1, 1, 0], "angle": 50}}, {"translate": [0, 0.5, -0.4]}])",
    R"([{"rotate": {"axis": [0, 1, 0], "angle": 120}}, {"translate": [0.9, 0.35, 0.3]}])"};

std::string steps_of(const std::string& t) {
    return t[0] == '[' ? t.substr(1, t.size() - 2) : t;
}

TEST(Instances, AnInstancedMeshRendersAsTheObjectsWrittenOut) {
    const std::string dir = make_temp_dir("instances-mesh");
    const std::string ball = write_smooth_ball(dir);
    const std::string own = R"({"scale": [0.3, 0.25, 0.3]})";
    std::string instanced =
        R"(,
        {"name": "balls", "shape": {"type": "mesh", "file": ")" +
        ball +
        R"("}, "material": {"type": "principled", "base_color": [0.7, 0.4, 0.3], "roughness": 0.3},
         "transform": )" +
        own + R"(, "instances": [)";
    std::string written;
    for (int k = 0; k < 3; ++k) {
        instanced += std::string(k ? ", " : "") + kPlacements[k];
        written +=
            R"(,
        {"name": "ball)" +
            std::to_string(k) + R"(", "shape": {"type": "mesh", "file": ")" + ball +
            R"("}, "material": {"type": "principled", "base_color": [0.7, 0.4, 0.3], "roughness": 0.3},
         "transform": [)" +
            own + ", " + steps_of(kPlacements[k]) + "]}";
    }
    instanced += "]}";
    const auto a = scene_from_json(scene_with(instanced), dir);
    const auto b = scene_from_json(scene_with(written), dir);
    expect_same_picture(render_image(*a), render_image(*b));
    // And the pictures are not both of nothing: without the balls the floor is all there is.
    const auto none = scene_from_json(scene_with(""), dir);
    const Image ia = render_image(*a), in = render_image(*none);
    double diff = 0, total = 0;
    for (size_t i = 0; i < ia.data.size(); ++i)
        diff += std::fabs(ia.data[i] - in.data[i]), total += in.data[i];
    EXPECT_GT(diff, 0.05 * total);
}

TEST(Instances, AnInstancedMediumRendersAsTheMediaWrittenOut) {
    const std::string dir = make_temp_dir("instances-medium");
    const std::string blob = write_blob(dir);
    const std::string own = R"({"scale": 0.5})";
    auto medium = [&](const std::string& extra) {
        return R"("medium": {"type": "vdb", "file": ")" + blob + R"(", "albedo": [0.9, 0.8, 0.6])" +
               extra + "}";
    };
    std::string instanced = R"(,
        {"name": "blobs", )" +
                            medium("") + R"(, "transform": )" + own + R"(, "instances": [)";
    std::string shared, separate;
    for (int k = 0; k < 3; ++k) {
        instanced += std::string(k ? ", " : "") + kPlacements[k];
        const std::string xf = R"(, "transform": [)" + own + ", " + steps_of(kPlacements[k]) + "]}";
        shared += R"(,
        {"name": "blob)" +
                  std::to_string(k) + R"(", )" + medium("") + xf;
        // A different setting text (the same value) makes each its own load.
        const char* same_g[3] = {"", ", \"g\": 0", ", \"g\": 0.0"};
        separate += R"(,
        {"name": "blob)" +
                    std::to_string(k) + R"(", )" + medium(same_g[k]) + xf;
    }
    instanced += "]}";
    const auto a = scene_from_json(scene_with(instanced), dir);
    const auto b = scene_from_json(scene_with(shared), dir);
    const auto c = scene_from_json(scene_with(separate), dir);
    ASSERT_EQ(a->media.size(), 3u);
    ASSERT_EQ(b->media.size(), 3u);
    ASSERT_EQ(c->media.size(), 3u);
    // Instances and objects with the same grids and settings share one loaded medium.
    EXPECT_EQ(a->media[0].get(), a->media[2].get());
    EXPECT_EQ(b->media[0].get(), b->media[1].get());
    EXPECT_EQ(b->media[0].get(), b->media[2].get());
    EXPECT_NE(c->media[0].get(), c->media[1].get());
    const Image ic = render_image(*c);
    expect_same_picture(render_image(*a), ic, 0.03);
    expect_same_picture(render_image(*b), ic, 0.03);
}

// Rays along -z at height y over a straight curve along x at the origin (radius 0.1).
struct CurveProbe {
    bool hit;
    float t;
    Vec3 ng;
};
CurveProbe probe(const Accel& accel, float x, float y) {
    SurfaceHit h;
    const Ray r{{x, y, 5}, {0, 0, -1}};
    const bool hit = accel.intersect(r, 0, 100, &h);
    return {hit, h.t, h.ng};
}

CurveSet straight_curve(CurveStyle style) {
    return parse_curves("umbra-curves 1\n-1 0 0 0.1  0 0 0 0.1  1 0 0 0.1\n", "line", style);
}

TEST(Curves, RoundCurvesAreTubesOfTheirRadius) {
    for (bool instanced : {false, true}) {
        CurveSet c = straight_curve(CurveStyle::Round);
        // The instance doubles the tube and lifts it by 0.5: probes scale the same way.
        const std::vector<Mat4> inst = {
            Transform(Transform::translate(Vec3(0, 0.5f, 0)) * Transform::scale(Vec3(2.0f)))
                .matrix()};
        Accel accel;
        accel.add_curves(c, 0, -1, instanced ? &inst : nullptr);
        accel.commit();
        const float s = instanced ? 2 : 1, y0 = instanced ? 0.5f : 0;
        for (float d : {-0.095f, -0.05f, 0.0f, 0.03f, 0.08f}) {
            const CurveProbe p = probe(accel, 0.3f * s, y0 + d * s);
            ASSERT_TRUE(p.hit) << d;
            const float z = std::sqrt(0.01f - d * d);
            EXPECT_NEAR(p.t, 5 - z * s, 2e-3f * s) << d;
            // The normal points from the axis to the hit.
            EXPECT_NEAR(p.ng.y, d / 0.1f, 0.02f) << d;
            EXPECT_NEAR(p.ng.z, z / 0.1f, 0.02f) << d;
        }
        EXPECT_FALSE(probe(accel, 0.3f * s, y0 + 0.105f * s).hit);
        EXPECT_FALSE(probe(accel, 1.2f * s, y0).hit); // past the end cap
    }
}

TEST(Curves, FlatCurvesAreRibbonsFacingTheRay) {
    Accel accel;
    const CurveSet c = straight_curve(CurveStyle::Flat);
    accel.add_curves(c, 0, -1);
    accel.commit();
    for (float d : {-0.09f, 0.0f, 0.07f}) {
        const CurveProbe p = probe(accel, -0.4f, d);
        ASSERT_TRUE(p.hit) << d;
        EXPECT_NEAR(p.t, 5, 2e-3f);
        EXPECT_NEAR(p.ng.z, 1, 1e-3f); // towards the ray's origin
    }
    EXPECT_FALSE(probe(accel, -0.4f, 0.11f).hit);
}

// A round tube lit by a directional light from the camera's side: Lambert's cosine across it,
// cos = sqrt(1 - (y / r)^2) at height y, averaged over each pixel row by the box filter.
TEST(Curves, ALitTubeFollowsLambertAcrossIt) {
    const std::string dir = make_temp_dir("curves-lambert");
    write_file(dir, "tube.curves", "umbra-curves 1\n# one tube along x\n-5 0 0 0.5 5 0 0 0.5\n");
    const int h = 40;
    // A camera 1000 units away with a 0.1146-degree field: the frame is 2 units high, so the
    // tube (1 unit across) spans the middle 20 rows.
    const std::string json =
        R"({
      "render": {"resolution": [8, )" +
        std::to_string(h) +
        R"(], "spp": 256, "max_depth": 1, "seed": 9, "filter": {"type": "box"}},
      "camera": {"eye": [0, 0, 1000], "target": [0, 0, 0], "fov": 0.11459156},
      "objects": [{"name": "tube", "shape": {"type": "curves", "file": "tube.curves"},
                   "material": {"type": "diffuse", "albedo": 0.5}}],
      "lights": [{"type": "directional", "direction": [0, 0, -1], "irradiance": 3.14159265}]
    })";
    const Image img = render_image(*scene_from_json(json, dir));
    for (int y = 0; y < h; ++y) {
        // Row y spans heights [1 - (y + 1) / 20, 1 - y / 20]; L = albedo / pi * E * cos.
        const double top = 1 - y / 20.0, bottom = 1 - (y + 1) / 20.0;
        double expected = 0;
        const int n = 400;
        for (int i = 0; i < n; ++i) {
            const double yy = bottom + (top - bottom) * (i + 0.5) / n;
            if (std::fabs(yy) < 0.5) expected += 0.5 * std::sqrt(1 - 4 * yy * yy) / n;
        }
        double mean = 0;
        for (int x = 0; x < img.width; ++x) mean += img.at(x, y, 1) / img.width;
        EXPECT_NEAR(mean, expected, 0.01 + 0.02 * expected) << "row " << y;
    }
}

std::string load_error(const std::string& json, const std::string& dir) {
    try {
        scene_from_json(json, dir);
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}

TEST(Instances, BadInstanceListsAndCurveFilesAreRefusedWithTheirPlace) {
    const std::string dir = make_temp_dir("instances-errors");
    auto with_object = [](const std::string& o) { return scene_with(",\n" + o); };
    struct Bad {
        std::string file, text, object;
        std::vector<std::string> expect;
    };
    const std::vector<Bad> bad = {
        {"a.instances",
         "umbra-instance 1\n1 0 0 0 0 1 0 0 0 0 1 0\n",
         R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "instances": {"file": "a.instances"}})",
         {"objects[1].instances.file", "a.instances:1:", "header"}},
        {"b.instances",
         "umbra-instances 1\n# ok\n1 0 0 0 0 1 0 0 0 0 1\n",
         R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "instances": {"file": "b.instances"}})",
         {"b.instances:3:", "12 numbers", "has 11"}},
        {"c.instances",
         "umbra-instances 1\n1 0 0 0 0 0 0 0 0 0 1 0\n",
         R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "instances": {"file": "c.instances"}})",
         {"c.instances:2:", "singular"}},
        {"d.instances",
         "umbra-instances 1\n1 0 0 nan 0 1 0 0 0 0 1 0\n",
         R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "instances": {"file": "d.instances"}})",
         {"d.instances:2:", "'nan' is not a finite number"}},
        {"e.curves",
         "umbra-curves 1\n0 0 0 0.1\n",
         R"({"name": "g", "shape": {"type": "curves", "file": "e.curves"}, "material": {"type": "diffuse"}})",
         {"objects[1].shape.file", "e.curves:2:", "at least 2 points"}},
        {"f.curves",
         "umbra-curves 1\n0 0 0 0.1 1 0 0 0\n",
         R"({"name": "g", "shape": {"type": "curves", "file": "f.curves"}, "material": {"type": "diffuse"}})",
         {"f.curves:2:", "radius must be > 0"}},
        {"g.curves",
         "umbra-curves 1\n# nothing\n",
         R"({"name": "g", "shape": {"type": "curves", "file": "g.curves", "style": "flat"}, "material": {"type": "diffuse"}})",
         {"g.curves", "no curves"}},
        {"h.curves",
         "umbra-curves 1\n0 0 0 0.1 1 0 0 0.1\n",
         R"({"name": "g", "shape": {"type": "curves", "file": "h.curves", "style": "square"}, "material": {"type": "diffuse"}})",
         {"objects[1].shape.style", "round, flat"}},
        {"",
         "",
         R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "instances": []})",
         {"objects[1].instances", "no instances"}},
        {"",
         "",
         R"({"name": "b", "shape": {"type": "sphere"}, "material": {"type": "diffuse"}, "instances": [{"translate": [1, 0, 0]}]})",
         {"objects[1].shape.type", "sphere cannot be instanced"}},
        {"",
         "",
         R"({"name": "b", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": 1}, "instances": [{"translate": [1, 0, 0]}]})",
         {"objects[1].material", "instanced object cannot be emissive"}},
    };
    for (const Bad& b : bad) {
        if (!b.file.empty()) write_file(dir, b.file, b.text);
        const std::string e = load_error(with_object(b.object), dir);
        for (const std::string& part : b.expect)
            EXPECT_NE(e.find(part), std::string::npos) << "'" << part << "' not in: " << e;
        EXPECT_LT(e.size(), 600u) << e;
    }
    // Media instances count against the 64 media of a scene.
    std::string many;
    for (int k = 0; k < 65; ++k) many += std::string(k ? ", " : "") + R"({"translate": [0, 0, 0]})";
    const std::string e = load_error(
        with_object(
            R"({"name": "fog", "medium": {"type": "homogeneous", "density": 1}, "instances": [)" +
            many + "]}"),
        dir);
    EXPECT_NE(e.find("objects[1].instances"), std::string::npos) << e;
    EXPECT_NE(e.find("at most 64 media"), std::string::npos) << e;
}

// The coordinator's frame merger builds scenes for their layout only and never parses uploads
// (scene_loader.h): instance and curve files are not read there.
TEST(Instances, ALayoutOnlyLoadReadsNeitherInstanceNorCurveFiles) {
    const std::string dir = make_temp_dir("instances-layout");
    write_file(dir, "junk.instances", "not an instance file");
    write_file(dir, "junk.curves", "\x01\x02 not curves");
    const std::string json = scene_with(R"(,
        {"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "instances": {"file": "junk.instances"}},
        {"name": "g", "shape": {"type": "curves", "file": "junk.curves"}, "material": {"type": "diffuse"}})");
    EXPECT_NE(load_error(json, dir), "");
    LoadOptions layout;
    layout.layout_only = true;
    const auto scene = load_scene_from_string(json, "layout.json", dir, {}, layout);
    EXPECT_EQ(scene->objects.size(), 3u);
}

TEST(Instances, AnInstanceFileGivesTheMatricesItLists) {
    const auto xf = parse_instance_file(
        "umbra-instances 1\n\n# two\n 2 0 0 1  0 2 0 2  0 0 2 3\n1 0 0 0 0 1 0 0 0 0 1 -4.5\n",
        "t.instances", 10);
    ASSERT_EQ(xf.size(), 2u);
    const Vec3 p = xf[0].point(Vec3(1, 1, 1));
    EXPECT_FLOAT_EQ(p.x, 3);
    EXPECT_FLOAT_EQ(p.y, 4);
    EXPECT_FLOAT_EQ(p.z, 5);
    EXPECT_FLOAT_EQ(xf[1].point(Vec3(0.0f)).z, -4.5f);
    EXPECT_THROW(parse_instance_file("umbra-instances 1\n1 0 0 0 0 1 0 0 0 0 1 0\n"
                                     "1 0 0 0 0 1 0 0 0 0 1 0\n",
                                     "t", 1),
                 std::runtime_error);
}

} // namespace
} // namespace umbra::test
