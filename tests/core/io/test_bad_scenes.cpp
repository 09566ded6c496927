// Bad scene files: each must be refused with a message naming the file, the JSON path (or line)
// and the problem. Never a crash, never a silent default.
#include <gtest/gtest.h>

#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

struct BadScene {
    const char* name;
    std::string json;
    std::vector<std::string> expect; // substrings of the message
};

// What ctest and gtest print for a case: its name, not the struct's bytes.
void PrintTo(const BadScene& c, std::ostream* os) {
    *os << c.name;
}

const std::string kCamera = R"("camera": {"eye": [0, 0, 5], "target": [0, 0, 0]})";
const std::string kLight =
    R"("lights": [{"type": "point", "position": [0, 2, 0], "intensity": 1}])";
std::string with_objects(const std::string& objects, const std::string& extra = "") {
    return "{" + kCamera + ", " + kLight + ", \"objects\": [" + objects + "]" + extra + "}";
}
const std::string kBall =
    R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "diffuse"}})";

std::vector<BadScene> cases() {
    return {
        {"frame_step_zero",
         with_objects(kBall, R"(, "render": {"frames": [1, 4], "frame_step": 0})"),
         {"render.frame_step", "out of range"}},
        {"visible_not_boolean",
         with_objects(
             R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "diffuse"},
                         "visible": "no"})"),
         {"objects[0].visible", "expected true or false"}},
        {"motion_files_not_array",
         with_objects(R"({"name": "m", "shape": {"type": "quad", "motion_files": "a.obj"},
                         "material": {"type": "diffuse"}})"),
         {"objects[0].shape", "motion_files"}},
        {"keyframed_visible_not_boolean",
         with_objects(
             R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "diffuse"},
                         "visible": {"keyframes": [{"frame": 1, "value": true}, {"frame": 2.5, "value": 1}]}})"),
         {"objects[0].visible.keyframes[1].value", "differ in structure"}},
        {"not_json",
         "{\"camera\": {\n  \"eye\": [0, 0, 5],,\n}",
         {"bad.json:2:", "not valid JSON"}},
        {"unknown_light_selection",
         with_objects(kBall, R"(, "render": {"light_selection": "bvh"})"),
         {"render.light_selection", "unknown strategy 'bvh'",
          "allowed: auto, all, tree, power, uniform"}},
        {"unknown_medium_light_sampling",
         with_objects(kBall, R"(, "render": {"medium_light_sampling": "track_length"})"),
         {"render.medium_light_sampling", "unknown strategy 'track_length'",
          "allowed: equiangular, distance"}},
        {"rr_threshold_zero",
         with_objects(kBall, R"(, "render": {"rr_threshold": 0})"),
         {"render.rr_threshold", "out of range"}},
        {"unknown_control_extinction",
         with_objects(kBall, R"(, "render": {"control_extinction": "mean"})"),
         {"render.control_extinction", "unknown control 'mean'", "allowed: minorant, none"}},
        {"unknown_caster_events",
         with_objects(kBall,
                      R"(, "shadow_layers": {"casters": ["ball"], "caster_events": "both"})"),
         {"shadow_layers.caster_events", "unknown caster_events 'both'",
          "allowed: auto, split, light_first, choose"}},
        {"unknown_area_light_sampling",
         with_objects(kBall, R"(, "render": {"area_light_sampling": "sphere"})"),
         {"render.area_light_sampling", "unknown strategy 'sphere'", "solid_angle, area"}},
        {"unknown_top_key",
         with_objects(kBall, R"(, "objets": [])"),
         {"objets", "unknown key", "did you mean 'objects'"}},
        {"unknown_nested_key",
         with_objects(
             R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "diffuse", "albdo": 0.5}})"),
         {"objects[0].material.albdo", "unknown key", "albedo"}},
        {"wrong_type",
         with_objects(
             R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "diffuse", "albedo": "red"}})"),
         {"objects[0].material.albedo", "expected a colour", "a string"}},
        {"albedo_out_of_range",
         with_objects(
             R"({"name": "a", "shape": {"type": "box"}, "material": {"type": "diffuse"}}, {"name": "b", "shape": {"type": "sphere"}, "material": {"type": "diffuse", "albedo": [0.5, 1.5, 0.2]}})"),
         {"objects[1].material.albedo[1]", "out of range"}},
        {"negative_spp",
         with_objects(kBall, R"(, "render": {"spp": -4})"),
         {"render.spp", "out of range"}},
        {"zero_resolution",
         with_objects(kBall, R"(, "render": {"resolution": [0, 64]})"),
         {"render.resolution[0]", "out of range"}},
        {"missing_mesh_file",
         with_objects(
             R"({"name": "m", "shape": {"type": "mesh", "file": "nope.obj"}, "material": {"type": "diffuse"}})"),
         {"objects[0].shape.file", "file not found", "nope.obj"}},
        {"missing_vdb_file",
         with_objects(R"({"name": "smoke", "medium": {"type": "vdb", "file": "nope.vdb"}})"),
         {"objects[0].medium.file", "file not found"}},
        {"corrupt_vdb_file",
         with_objects(R"({"name": "smoke", "medium": {"type": "vdb", "file": "corrupt.vdb"}})"),
         {"objects[0].medium.file", "corrupt.vdb", "cannot read OpenVDB"}},
        {"corrupt_obj_file",
         with_objects(
             R"({"name": "m", "shape": {"type": "mesh", "file": "corrupt.obj"}, "material": {"type": "diffuse"}})"),
         {"objects[0].shape.file", "corrupt.obj"}},
        {"open_medium_bounds",
         with_objects(
             R"({"name": "fog", "medium": {"type": "homogeneous", "density": 1, "bounds": {"type": "mesh", "file": "open.obj"}}})"),
         {"objects[0].medium.bounds.file", "closed mesh", "open edges"}},
        {"duplicate_name",
         with_objects(kBall + ", " + kBall),
         {"objects[1].name", "duplicate name 'ball'"}},
        {"unknown_material_ref",
         with_objects(R"({"name": "ball", "shape": {"type": "sphere"}, "material": "chrome"})"),
         {"objects[0].material", "unknown material 'chrome'"}},
        {"shape_and_medium",
         with_objects(
             R"({"name": "x", "shape": {"type": "sphere"}, "medium": {"type": "homogeneous", "density": 1}, "material": "m"})"),
         {"objects[0]", "exactly one of 'shape' or 'medium'"}},
        {"missing_camera",
         "{" + kLight + R"(, "objects": [])" + "}",
         {"missing required key 'camera'"}},
        {"singular_matrix",
         with_objects(
             R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "transform": {"matrix": [1,0,0,0, 0,0,0,0, 0,0,1,0, 0,0,0,1]}})"),
         {"objects[0].transform.matrix", "singular"}},
        {"zero_scale",
         with_objects(
             R"({"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "transform": {"scale": [1, 0, 1]}})"),
         {"objects[0].transform.scale", "non-zero"}},
        {"no_lights", "{" + kCamera + R"(, "objects": [)" + kBall + "]}", {"no light"}},
        {"unknown_light_type",
         "{" + kCamera + R"(, "objects": [], "lights": [{"type": "laser"}]})",
         {"lights[0].type", "unknown light type 'laser'"}},
        {"fov_out_of_range",
         R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 180}, )" + kLight +
             R"(, "objects": []})",
         {"camera.fov", "out of range"}},
        {"huge_number", with_objects(kBall, R"(, "render": {"max_depth": 1e400})"), {"bad.json"}},
    };
}

class BadSceneTest : public ::testing::TestWithParam<BadScene> {};

TEST_P(BadSceneTest, IsRefusedWithAClearMessage) {
    const BadScene& c = GetParam();
    const std::string dir = make_temp_dir(c.name);
    write_file(dir, "corrupt.vdb", "this is not an OpenVDB file at all");
    write_file(dir, "corrupt.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
    write_file(dir, "open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const std::string path = write_file(dir, "bad.json", c.json);
    try {
        load_scene(path);
        FAIL() << "scene was accepted: " << c.json;
    } catch (const SceneError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("bad.json"), std::string::npos) << msg;
        for (const std::string& s : c.expect)
            EXPECT_NE(msg.find(s), std::string::npos) << "'" << s << "' not in: " << msg;
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, BadSceneTest, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(BadScene, CliExitsNonZeroWithTheMessage) {
    const std::string dir = make_temp_dir("cli-bad");
    const std::string path = write_file(dir, "typo.json", with_objects(kBall, R"(, "rendr": {})"));
    std::string out;
    const int rc =
        run_command(std::string(UMBRA_CLI) + " render " + path + " -o " + dir + "/x.exr", &out);
    EXPECT_NE(rc, 0);
    EXPECT_NE(out.find("typo.json"), std::string::npos) << out;
    EXPECT_NE(out.find("unknown key 'rendr'"), std::string::npos) << out;
    EXPECT_FALSE(std::filesystem::exists(dir + "/x.exr"));
    // A missing scene file.
    EXPECT_NE(run_command(std::string(UMBRA_CLI) + " render " + dir + "/missing.json", &out), 0);
    EXPECT_NE(out.find("missing.json"), std::string::npos) << out;
}

} // namespace
} // namespace umbra::test
