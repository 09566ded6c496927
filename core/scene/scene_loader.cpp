#include "core/scene/scene_loader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/media/black_medium.h"
#include "core/media/homogeneous_medium.h"
#include "core/media/vdb_medium.h"
#include "core/scene/instance_file.h"
#include "core/scene/scene_assets.h"
#include "core/scene/sequence.h"

namespace umbra {
namespace {

// A damaged file can make a reader ask for any amount of memory; under a memory limit
// (umbra-validate, umbra-worker --max-memory) that ends here, with the file named.
// Instances per object: 4 M transforms are some 500 MB with their inverses.
constexpr size_t kMaxInstances = size_t(1) << 22;

constexpr const char* kOutOfMemory =
    "out of memory reading this file (the process's memory limit was reached: the file is "
    "damaged or too large)";

namespace fs = std::filesystem;
using nlohmann::json;

class Loader {
public:
    Loader(const std::string& name, const std::string& base_dir, const SceneEdits& edits,
           const LoadOptions& options)
        : name_(name), base_(base_dir), edits_(edits), options_(options) {}
    std::unique_ptr<Scene> load(const json& doc);

private:
    std::string name_, base_;
    const SceneEdits& edits_;
    const LoadOptions& options_;
    int frame_ = 1;
    std::unique_ptr<Scene> scene_;
    struct CasterRef {
        std::string name, path;
        float skip_probability;
    };
    std::vector<CasterRef> casters_;
    std::vector<std::pair<std::string, std::string>> catcher_names_, no_self_shadow_names_;
    std::map<std::string, int> material_names_;
    std::map<std::string, std::string> used_names_; // object/light name -> JSON path

    std::string resolve(const JsonNode& n) const {
        const std::string f = expand_frame_pattern(n.string(), frame_);
        if (f.empty()) n.fail("file name is empty");
        if (options_.on_asset) options_.on_asset(f);
        if (options_.assets) {
            // Names resolve against the scene's folder inside the job (scene_assets.h).
            const auto it = options_.assets->find(job_asset_name(options_.display_name, f));
            if (it == options_.assets->end())
                n.fail("asset '" + f + "' is not among the job's assets");
            return it->second;
        }
        const fs::path p(f);
        const std::string full =
            p.is_absolute() ? f : (fs::path(base_) / p).lexically_normal().string();
        if (!fs::exists(full)) n.fail("file not found: " + full);
        if (!fs::is_regular_file(full)) n.fail("not a regular file: " + full);
        return full;
    }
    // The file's name as the scene writes it (frame pattern expanded): its extension says the
    // format, since a farm asset's resolved path is a content-addressed blob without one.
    std::string asset_name(const JsonNode& n) const {
        return expand_frame_pattern(n.string(), frame_);
    }
    void claim_name(const JsonNode& n, const std::string& name) {
        if (name.empty()) n.fail("name must not be empty");
        const auto [it, fresh] = used_names_.emplace(name, n.path());
        if (!fresh) n.fail("duplicate name '" + name + "' (already used by " + it->second + ")");
    }

    void read_render(const JsonNode& n);
    void read_camera(const JsonNode& n);
    CameraPose read_camera_pose(const JsonNode& n);
    // Motion blur: the document resolved at each motion step's time (empty with the shutter
    // closed). Only transforms, the camera and lights' placement are read from them; everything
    // else keeps the frame's value (docs/scene-format.md, "Motion blur").
    std::vector<json> step_docs_;
    // The same JSON value in step k's document, by the path of `n` in the frame's.
    JsonNode at_step(size_t k, const std::string& section, size_t index) const {
        const json& v = step_docs_[k].at(section).at(index);
        return JsonNode(v, section + "[" + std::to_string(index) + "]", name_);
    }
    size_t object_index_ = 0, light_index_ = 0;
    Material read_material(const JsonNode& n, std::vector<TextureBinding>* textures);
    int add_material(const Material& m, std::vector<TextureBinding> textures);
    int material_ref(const JsonNode& n);
    // A colour or number input given as {"texture": ...}; false if `n` is a plain value.
    bool read_texture_input(const JsonNode& n, MaterialInput in, std::vector<TextureBinding>* out);
    int open_texture(const JsonNode& file);
    std::map<std::string, int> texture_index_; // resolved path -> Scene::textures
    void read_object(const JsonNode& n);
    std::vector<Transform> read_instances(const JsonNode& n);
    // A mesh's `motion_files`, one per motion step, placed by the object's transform at each
    // step: the mesh's step vertices (TriangleMesh::step_positions).
    void read_deformation(const JsonNode& files, const std::vector<Transform>& steps,
                          TriangleMesh& mesh);
    // VDB media already loaded, by file and settings: objects that use the same grids with the
    // same settings share one copy (docs/scene-format.md, "Instances"), placed by the
    // object's transform relative to the one it was built with.
    std::map<std::string, std::pair<std::shared_ptr<Medium>, Transform>> loaded_vdbs_;
    void read_light(const JsonNode& n);
    void read_shadow_layers(const JsonNode& n);
    void apply_edits();
    void resolve_casters();
    Transform read_transform(const JsonNode& n);
    Transform read_transform_op(const JsonNode& n);
};

Transform Loader::read_transform_op(const JsonNode& n) {
    n.expect_object();
    if (n.raw().size() != 1)
        n.fail("a transform step has exactly one of translate, rotate, scale, matrix, look_at");
    try {
        if (auto t = n.get("translate")) return Transform::translate(t->vec3());
        if (auto s = n.get("scale")) {
            const Vec3 v = s->is_number() ? Vec3(float(s->number())) : s->vec3();
            if (v.x == 0 || v.y == 0 || v.z == 0) s->fail("scale must be non-zero on every axis");
            return Transform::scale(v);
        }
        if (auto r = n.get("rotate")) {
            r->allow({"axis", "angle"});
            const Vec3 axis = r->at("axis").vec3();
            if (length(axis) == 0) r->at("axis").fail("rotation axis must be non-zero");
            return Transform::rotate(float(r->at("angle").number()), axis);
        }
        if (auto m = n.get("matrix")) {
            if (!m->is_array() || m->size() != 16)
                m->fail("expected 16 numbers (a row-major 4x4 matrix)");
            Mat4 mat;
            for (size_t i = 0; i < 16; ++i) mat.m[i] = float((*m)[i].number());
            if (mat(3, 0) != 0 || mat(3, 1) != 0 || mat(3, 2) != 0 || mat(3, 3) != 1)
                m->fail("the last row must be [0, 0, 0, 1] (affine transforms only)");
            try {
                return Transform(mat);
            } catch (const std::invalid_argument&) {
                m->fail("matrix is singular");
            }
        }
        if (auto l = n.get("look_at")) {
            l->allow({"eye", "target", "up"});
            const Vec3 eye = l->at("eye").vec3(), target = l->at("target").vec3();
            const Vec3 up = l->has("up") ? l->at("up").vec3() : Vec3(0, 1, 0);
            if (length(target - eye) == 0) l->fail("eye and target coincide");
            if (length(cross(up, target - eye)) < 1e-6f * length(target - eye) * length(up))
                l->fail("up is parallel to the viewing direction");
            return Transform::look_at(eye, target, up);
        }
    } catch (const std::invalid_argument& e) {
        n.fail(e.what());
    }
    n.fail("unknown transform step '" + n.raw().begin().key() +
           "'; allowed: translate, rotate, scale, matrix, look_at");
}

Transform Loader::read_transform(const JsonNode& n) {
    if (n.is_object()) return read_transform_op(n);
    if (!n.is_array()) n.fail("expected a transform step (object) or an array of steps");
    // Steps apply in order: the first listed acts on the object first.
    Transform t;
    for (size_t i = 0; i < n.size(); ++i) t = read_transform_op(n[i]) * t;
    return t;
}

void Loader::read_render(const JsonNode& n) {
    n.allow({"resolution", "spp", "max_depth", "rr_depth", "rr_threshold", "seed", "filter", "crop",
             "frames", "frame_step", "direct_lighting", "texture_cache_mb", "shutter", "motion_steps", "fps",
             "light_selection", "area_light_sampling", "sobol_dimensions", "medium_light_sampling",
             "control_extinction"});
    RenderSettings& s = scene_->settings;
    Camera& c = scene_->camera;
    if (auto r = n.get("resolution")) {
        if (!r->is_array() || r->size() != 2) r->fail("expected [width, height]");
        c.width = (*r)[0].integer(1, 16384);
        c.height = (*r)[1].integer(1, 16384);
    }
    s.spp = n.integer_or("spp", s.spp, 1, 1 << 20);
    if (auto sh = n.get("shutter")) {
        if (!sh->is_array() || sh->size() != 2)
            sh->fail("expected [open, close] in frames relative to the frame, e.g. [-0.25, 0.25]");
        s.shutter.open = float((*sh)[0].number(-100, 100));
        s.shutter.close = float((*sh)[1].number(-100, 100));
        if (s.shutter.close < s.shutter.open) sh->fail("the shutter closes before it opens");
    }
    s.motion_steps = n.integer_or("motion_steps", s.motion_steps, 2, 64);
    s.fps = float(n.number_or("fps", s.fps, 1e-3, 1e6));
    s.texture_cache_mb = n.number_or("texture_cache_mb", s.texture_cache_mb, 16, 1 << 20);
    s.max_depth = n.integer_or("max_depth", s.max_depth, 1, 1024);
    s.rr_depth = n.integer_or("rr_depth", s.rr_depth, 1, 1024);
    s.rr_threshold = float(n.number_or("rr_threshold", s.rr_threshold, 0.01, 1));
    s.sobol_dimensions = n.integer_or("sobol_dimensions", s.sobol_dimensions, 0, 1 << 16);
    if (auto sd = n.get("seed")) s.seed = sd->uinteger();
    if (auto dl = n.get("direct_lighting")) {
        const std::string v = dl->string();
        if (v == "mis")
            s.direct_lighting = DirectLighting::Mis;
        else if (v == "light")
            s.direct_lighting = DirectLighting::LightOnly;
        else if (v == "bsdf")
            s.direct_lighting = DirectLighting::BsdfOnly;
        else
            dl->fail("unknown strategy '" + v + "'; allowed: mis, light, bsdf");
    }
    if (auto ls = n.get("light_selection")) {
        const std::string v = ls->string();
        if (v == "auto")
            s.light_selection = LightSelection::Auto;
        else if (v == "tree")
            s.light_selection = LightSelection::Tree;
        else if (v == "power")
            s.light_selection = LightSelection::Power;
        else if (v == "uniform")
            s.light_selection = LightSelection::Uniform;
        else if (v == "all")
            s.light_selection = LightSelection::All;
        else
            ls->fail("unknown strategy '" + v + "'; allowed: auto, all, tree, power, uniform");
    }
    if (auto as = n.get("area_light_sampling")) {
        const std::string v = as->string();
        if (v != "solid_angle" && v != "area")
            as->fail("unknown strategy '" + v + "'; allowed: solid_angle, area");
        s.solid_angle_area_lights = v == "solid_angle";
    }
    if (auto ms = n.get("medium_light_sampling")) {
        const std::string v = ms->string();
        if (v != "equiangular" && v != "distance")
            ms->fail("unknown strategy '" + v + "'; allowed: equiangular, distance");
        s.equiangular = v == "equiangular";
    }
    if (auto ce = n.get("control_extinction")) {
        const std::string v = ce->string();
        if (v != "minorant" && v != "none")
            ce->fail("unknown control '" + v + "'; allowed: minorant, none");
        s.control_extinction = v == "minorant";
    }
    c.crop_x0 = 0, c.crop_y0 = 0, c.crop_x1 = c.width, c.crop_y1 = c.height;
    if (auto cr = n.get("crop")) {
        if (!cr->is_array() || cr->size() != 4) cr->fail("expected [x0, y0, x1, y1] in pixels");
        c.crop_x0 = (*cr)[0].integer(0, c.width - 1);
        c.crop_y0 = (*cr)[1].integer(0, c.height - 1);
        c.crop_x1 = (*cr)[2].integer(c.crop_x0 + 1, c.width);
        c.crop_y1 = (*cr)[3].integer(c.crop_y0 + 1, c.height);
    }
    if (auto f = n.get("filter")) {
        f->allow({"type", "radius"});
        const std::string t = f->at("type").string();
        if (t == "box") {
            s.filter = FilterType::Box;
            s.filter_radius = 0.5f;
        } else if (t == "gaussian") {
            s.filter = FilterType::Gaussian;
            s.filter_radius = 1.5f;
        } else if (t == "blackman-harris") {
            s.filter = FilterType::BlackmanHarris;
            s.filter_radius = 2.0f;
        } else
            f->at("type").fail("unknown filter '" + t +
                               "'; allowed: box, gaussian, blackman-harris");
        s.filter_radius = float(f->number_or("radius", s.filter_radius, 0.1, 8));
    }
}

void Loader::read_camera(const JsonNode& n) {
    const CameraPose pose = read_camera_pose(n);
    Camera& c = scene_->camera;
    c.camera_to_world = pose.camera_to_world;
    c.fov_y_degrees = pose.fov_y_degrees;
    c.lens_radius = pose.lens_radius;
    c.focus_distance = pose.focus_distance;
    c.motion.clear();
    bool moves = false;
    std::vector<CameraPose> steps;
    for (size_t k = 0; k < step_docs_.size(); ++k) {
        const JsonNode sn(step_docs_[k].at("camera"), "camera", name_);
        steps.push_back(read_camera_pose(sn));
        const CameraPose& s = steps.back();
        moves = moves || s.camera_to_world.matrix().m != pose.camera_to_world.matrix().m ||
                s.fov_y_degrees != pose.fov_y_degrees || s.lens_radius != pose.lens_radius ||
                s.focus_distance != pose.focus_distance;
    }
    if (moves) c.motion = std::move(steps);
}

CameraPose Loader::read_camera_pose(const JsonNode& n) {
    n.allow({"type", "eye", "target", "up", "transform", "fov", "lens_radius", "focus_distance"});
    CameraPose c;
    if (n.has("type") && n.at("type").string() != "perspective")
        n.at("type").fail("unknown camera type '" + n.at("type").string() +
                          "'; allowed: perspective");
    if (n.has("transform")) {
        if (n.has("eye") || n.has("target"))
            n.fail("give either eye/target/up or transform, not both");
        c.camera_to_world = read_transform(n.at("transform"));
    } else {
        const Vec3 eye = n.at("eye").vec3(), target = n.at("target").vec3();
        const Vec3 up = n.has("up") ? n.at("up").vec3() : Vec3(0, 1, 0);
        if (length(target - eye) == 0) n.fail("eye and target coincide");
        if (length(cross(up, target - eye)) < 1e-6f * length(target - eye) * length(up))
            n.fail("up is parallel to the viewing direction");
        c.camera_to_world = Transform::look_at(eye, target, up);
    }
    c.fov_y_degrees = float(n.number_or("fov", 40, 0.01, 179.9));
    c.lens_radius = float(n.number_or("lens_radius", 0, 0, 1e6));
    c.focus_distance = float(n.number_or("focus_distance", 1, 1e-6, 1e9));
    return c;
}

Material Loader::read_material(const JsonNode& n, std::vector<TextureBinding>* tex) {
    n.expect_object();
    const std::string type = n.at("type").string();
    Material m;
    // A colour or number key that may be a texture.
    auto colour = [&](const char* key, Rgb fallback, MaterialInput in) {
        const auto v = n.get(key);
        if (v && read_texture_input(*v, in, tex))
            return in == MaterialInput::Emission ? Rgb(1.0f) : fallback;
        return v ? v->color(0, in == MaterialInput::Emission ? 1e9 : 1) : fallback;
    };
    auto number = [&](const char* key, double fallback, double lo, double hi, MaterialInput in) {
        const auto v = n.get(key);
        if (v && read_texture_input(*v, in, tex)) return float(fallback);
        return float(v ? v->number(lo, hi) : fallback);
    };
    auto normal_map = [&] {
        if (const auto v = n.get("normal_map")) {
            if (!v->is_object() || !v->has("texture"))
                v->fail("expected {\"texture\": FILE, \"strength\": NUMBER}");
            read_texture_input(*v, MaterialInput::NormalMap, tex);
        }
    };
    // Every surface may be cut out.
    auto alpha = [&] { m.alpha = number("alpha", 1, 0, 1, MaterialInput::Alpha); };
    if (type == "diffuse") {
        n.allow({"type", "albedo", "normal_map", "alpha"});
        m.type = MaterialType::Diffuse;
        m.albedo = colour("albedo", Rgb(0.8f), MaterialInput::Albedo);
        normal_map();
    } else if (type == "conductor" || type == "mirror") {
        n.allow({"type", "albedo", "roughness", "eta", "k", "normal_map", "alpha"});
        m.type = MaterialType::Conductor;
        m.albedo = colour("albedo", Rgb(0.95f), MaterialInput::Albedo);
        m.roughness =
            type == "mirror" ? 0.0f : number("roughness", 0.2, 0, 1, MaterialInput::Roughness);
        normal_map();
        if (type == "mirror" && n.has("roughness"))
            n.at("roughness").fail("a mirror has no roughness; use type conductor");
        if (n.has("eta") != n.has("k")) n.fail("give both eta and k, or neither");
        if (n.has("eta")) {
            m.use_complex_ior = true;
            m.eta = n.at("eta").color(0.01, 100);
            m.k = n.at("k").color(0, 100);
        }
    } else if (type == "dielectric" || type == "glass") {
        n.allow({"type", "ior", "transmittance", "roughness", "thin", "normal_map", "alpha"});
        m.type = MaterialType::Dielectric;
        m.ior = number("ior", 1.5, 1.0001, 4, MaterialInput::Ior);
        m.transmittance = colour("transmittance", Rgb(1.0f), MaterialInput::Transmittance);
        m.roughness = number("roughness", 0, 0, 1, MaterialInput::Roughness);
        m.thin = n.boolean_or("thin", false);
        if (m.thin && n.has("roughness"))
            n.at("roughness").fail("a thin dielectric is smooth; drop roughness or thin");
        normal_map();
    } else if (type == "principled") {
        n.allow({"type", "base_color", "metallic", "specular", "specular_tint", "roughness",
                 "anisotropic", "sheen", "sheen_tint", "clearcoat", "clearcoat_roughness", "ior",
                 "transmission", "transmission_roughness", "emission", "emission_strength", "alpha",
                 "normal_map", "two_sided_emission"});
        m.type = MaterialType::Principled;
        // Blender 3.4's defaults.
        m.albedo = colour("base_color", Rgb(0.8f), MaterialInput::Albedo);
        m.metallic = number("metallic", 0, 0, 1, MaterialInput::Metallic);
        m.specular = number("specular", 0.5, 0, 2, MaterialInput::Specular);
        m.specular_tint = number("specular_tint", 0, 0, 1, MaterialInput::SpecularTint);
        m.roughness = number("roughness", 0.5, 0, 1, MaterialInput::Roughness);
        m.sheen = number("sheen", 0, 0, 1, MaterialInput::Sheen);
        m.sheen_tint = number("sheen_tint", 0.5, 0, 1, MaterialInput::SheenTint);
        m.clearcoat = number("clearcoat", 0, 0, 1, MaterialInput::Clearcoat);
        m.clearcoat_roughness =
            number("clearcoat_roughness", 0.03, 0, 1, MaterialInput::ClearcoatRoughness);
        m.ior = number("ior", 1.45, 1.0001, 4, MaterialInput::Ior);
        m.transmission = number("transmission", 0, 0, 1, MaterialInput::Transmission);
        m.transmission_roughness =
            number("transmission_roughness", 0, 0, 1, MaterialInput::TransmissionRoughness);
        if (auto an = n.get("anisotropic"))
            if (an->number(0, 1) != 0)
                an->fail("anisotropic reflection is not supported yet; use 0");
        const float strength = float(n.number_or("emission_strength", 1, 0, 1e9));
        const size_t before = tex->size();
        m.emission = colour("emission", Rgb(0.0f), MaterialInput::Emission) * strength;
        if (tex->size() > before) tex->back().emission_strength = strength;
        m.two_sided = n.boolean_or("two_sided_emission", false);
        normal_map();
    } else if (type == "emission") {
        n.allow({"type", "radiance", "two_sided"});
        m.type = MaterialType::Emission;
        m.emission = n.at("radiance").color(0, 1e9);
        m.two_sided = n.boolean_or("two_sided", false);
    } else {
        n.at("type").fail("unknown material type '" + type +
                          "'; allowed: diffuse, conductor, mirror, dielectric, glass, principled, "
                          "emission");
    }
    if (type != "emission") alpha();
    return m;
}

int Loader::add_material(const Material& m, std::vector<TextureBinding> textures) {
    scene_->materials.push_back(m);
    scene_->material_textures.push_back(std::move(textures));
    return int(scene_->materials.size() - 1);
}

int Loader::material_ref(const JsonNode& n) {
    if (n.is_string()) {
        const auto it = material_names_.find(n.string());
        if (it == material_names_.end()) n.fail("unknown material '" + n.string() + "'");
        return it->second;
    }
    if (!n.is_object()) n.fail("expected a material name or an inline material object");
    std::vector<TextureBinding> tex;
    const Material m = read_material(n, &tex);
    return add_material(m, std::move(tex));
}

int Loader::open_texture(const JsonNode& file) {
    const std::string path = resolve(file);
    const auto it = texture_index_.find(path);
    if (it != texture_index_.end()) return it->second;
    SceneTexture t;
    t.path = path;
    t.name = asset_name(file);
    if (options_.layout_only) {
        t.info = {1, 1, 4, false}; // never read: the merger shades nothing
    } else {
        try {
            t.handle = TextureCache::instance().open(path, &t.info);
        } catch (const std::runtime_error& e) {
            file.fail(name_assets_in(e.what(), options_.assets
                                                   ? *options_.assets
                                                   : std::map<std::string, std::string>{}));
        } catch (const std::bad_alloc&) {
            file.fail(path + ": " + kOutOfMemory);
        }
    }
    scene_->textures.push_back(std::move(t));
    return texture_index_[path] = int(scene_->textures.size() - 1);
}

bool Loader::read_texture_input(const JsonNode& n, MaterialInput in,
                                std::vector<TextureBinding>* out) {
    if (!n.is_object()) return false;
    const bool colour = input_is_colour(in);
    if (in == MaterialInput::NormalMap)
        n.allow({"texture", "strength", "uv_transform"});
    else if (colour)
        n.allow({"texture", "colorspace", "scale", "uv_transform"});
    else
        n.allow({"texture", "colorspace", "scale", "uv_transform", "channel"});
    TextureBinding b;
    b.input = in;
    b.texture = open_texture(n.at("texture"));
    const SceneTexture& t = scene_->textures[size_t(b.texture)];
    // Colours painted in 8 bits are sRGB; float files, numbers and normals are data.
    b.srgb = colour && in != MaterialInput::NormalMap && !t.info.is_float;
    if (auto cs = n.get("colorspace")) {
        const std::string v = cs->string();
        if (v == "srgb")
            b.srgb = true;
        else if (v == "linear")
            b.srgb = false;
        else
            cs->fail("unknown colour space '" + v + "'; allowed: srgb, linear");
    }
    if (auto sc = n.get("scale"))
        b.scale = colour ? sc->color(0, 1e6) : Rgb(float(sc->number(0, 1e6)));
    // A cut-out reads the image's alpha when it has one (RGBA, or grey and alpha).
    if (in == MaterialInput::Alpha && (t.info.channels == 4 || t.info.channels == 2))
        b.channel = t.info.channels - 1;
    if (auto ch = n.get("channel")) {
        if (ch->is_string()) {
            const std::string c = ch->string();
            const std::string names = "rgba";
            if (c.size() != 1 || names.find(c[0]) == std::string::npos)
                ch->fail("unknown channel '" + c + "'; allowed: r, g, b, a or 0-3");
            b.channel = int(names.find(c[0]));
        } else {
            b.channel = ch->integer(0, 3);
        }
        if (b.channel >= t.info.channels && !options_.layout_only)
            ch->fail(t.name + " has " + std::to_string(t.info.channels) + " channel" +
                     (t.info.channels == 1 ? "" : "s") + "; channel " + std::to_string(b.channel) +
                     " does not exist");
    }
    if (in == MaterialInput::NormalMap) {
        b.strength = float(n.number_or("strength", 1, 0, 10));
        if (t.info.channels < 3 && !options_.layout_only)
            n.at("texture").fail(t.name + " has " + std::to_string(t.info.channels) +
                                 " channels; a normal map needs 3");
    }
    if (auto uvt = n.get("uv_transform")) {
        uvt->allow({"scale", "offset", "rotate"});
        float su = 1, sv = 1, ou = 0, ov = 0, deg = 0;
        if (auto sc = uvt->get("scale")) {
            if (sc->is_number()) {
                su = sv = float(sc->number(-1e6, 1e6));
            } else {
                if (!sc->is_array() || sc->size() != 2) sc->fail("expected a number or [u, v]");
                su = float((*sc)[0].number(-1e6, 1e6)), sv = float((*sc)[1].number(-1e6, 1e6));
            }
            if (su == 0 || sv == 0) sc->fail("scale must be non-zero");
        }
        if (auto of = uvt->get("offset")) {
            if (!of->is_array() || of->size() != 2) of->fail("expected [u, v]");
            ou = float((*of)[0].number(-1e6, 1e6)), ov = float((*of)[1].number(-1e6, 1e6));
        }
        deg = float(uvt->number_or("rotate", 0, -1e6, 1e6));
        // Scale, then rotate (counter-clockwise, degrees), then offset.
        const float r = deg * 0.017453292519943295f, c = std::cos(r), s = std::sin(r);
        const float m[6] = {c * su, -s * sv, ou, s * su, c * sv, ov};
        std::copy(m, m + 6, b.uv);
    }
    out->push_back(b);
    return true;
}

namespace {

// A medium's extinction: `key` (a number, or a colour for chromatic extinction) with "albedo",
// or "sigma_a" + "sigma_s" (numbers or colours). Returns the largest channel's extinction and
// sets the per-channel chroma (largest channel 1) and scattering albedo. For a grid the key is
// a scale (default 1); for a homogeneous medium it is required.
float read_extinction(const JsonNode& m, const char* key, Rgb* chroma, Rgb* albedo) {
    Rgb sigma_t(1.0f);
    if (m.has("sigma_a") || m.has("sigma_s")) {
        if (m.has(key))
            m.fail(std::string("give ") + key + " + albedo, or sigma_a + sigma_s, not both");
        if (m.has("albedo"))
            m.at("albedo").fail("albedo goes with " + std::string(key) +
                                "; with sigma_a and sigma_s it is implied");
        const Rgb sa = m.at("sigma_a").color(0, 1e9), ss = m.at("sigma_s").color(0, 1e9);
        sigma_t = sa + ss;
        for (int c = 0; c < 3; ++c) (*albedo)[c] = sigma_t[c] > 0 ? ss[c] / sigma_t[c] : 0.0f;
    } else {
        sigma_t = std::string(key) == "density" ? m.at(key).color(0, 1e9)
                                                : m.color_or(key, Rgb(1.0f), 0, 1e9);
        *albedo = m.color_or("albedo", Rgb(1.0f), 0, 1);
    }
    const float top = max_component(sigma_t);
    *chroma = top > 0 ? sigma_t / top : Rgb(1.0f);
    return top;
}

} // namespace

std::vector<Transform> Loader::read_instances(const JsonNode& n) {
    std::vector<Transform> out;
    if (n.is_object()) {
        n.allow({"file"});
        const std::string file = resolve(n.at("file"));
        if (options_.layout_only) return {Transform()}; // a stand-in: the file is not read
        try {
            out = load_instance_file(file, kMaxInstances);
        } catch (const std::runtime_error& e) {
            n.at("file").fail(e.what());
        } catch (const std::bad_alloc&) {
            n.at("file").fail(file + ": " + kOutOfMemory);
        }
        return out;
    }
    if (!n.is_array())
        n.fail("expected an array of transforms or {\"file\": ...} (an instance file)");
    if (n.size() == 0) n.fail("no instances");
    if (n.size() > kMaxInstances)
        n.fail("more than " + std::to_string(kMaxInstances) + " instances");
    for (size_t i = 0; i < n.size(); ++i) out.push_back(read_transform(n[i]));
    return out;
}

void Loader::read_deformation(const JsonNode& files, const std::vector<Transform>& steps,
                              TriangleMesh& mesh) {
    files.expect_array();
    if (files.size() != steps.size())
        files.fail("expected one mesh file per motion step (render.motion_steps is " +
                   std::to_string(steps.size()) + "), got " + std::to_string(files.size()));
    for (size_t k = 0; k < steps.size(); ++k) {
        const JsonNode f = files[k];
        const std::string path = resolve(f);
        TriangleMesh step;
        try {
            step = load_mesh_file(path, asset_name(f));
        } catch (const std::runtime_error& e) {
            f.fail(e.what());
        } catch (const std::bad_alloc&) {
            f.fail(path + ": " + kOutOfMemory);
        }
        // Embree interpolates vertices between time steps: every step must be the same mesh.
        if (step.positions.size() != mesh.positions.size() || step.indices != mesh.indices ||
            step.normals.size() != mesh.normals.size())
            f.fail("a deformation step must have the topology of 'file' (" +
                   std::to_string(mesh.positions.size()) + " vertices, " +
                   std::to_string(mesh.triangle_count()) + " triangles" +
                   (mesh.normals.empty() ? "" : ", normals") + "); this one has " +
                   std::to_string(step.positions.size()) + " vertices, " +
                   std::to_string(step.triangle_count()) + " triangles" +
                   (step.normals.empty() ? "" : ", normals") +
                   (step.positions.size() == mesh.positions.size() &&
                            step.triangle_count() == mesh.triangle_count()
                        ? " joined differently"
                        : ""));
        step.transform(steps[k]);
        mesh.step_positions.push_back(std::move(step.positions));
        if (!step.normals.empty()) mesh.step_normals.push_back(std::move(step.normals));
    }
}

void Loader::read_object(const JsonNode& n) {
    n.allow({"name", "shape", "material", "medium", "transform", "visible_to_camera", "instances",
             "visible"});
    SceneObject o;
    o.visible_to_camera = n.boolean_or("visible_to_camera", true);
    o.name = n.at("name").string();
    claim_name(n.at("name"), o.name);
    if (!n.boolean_or("visible", true)) {
        // Hidden on this frame (a keyframed `visible`, Blender's keyed render visibility): it
        // keeps its name, so the casters and catchers that list it stay valid and its layers
        // are black, but nothing of it is read, placed or lit.
        if (n.has("shape") == n.has("medium"))
            n.fail("an object has exactly one of 'shape' or 'medium'");
        o.hidden = true;
        o.kind = n.has("medium") ? ObjectKind::Medium : ObjectKind::Surface;
        scene_->objects.push_back(std::move(o));
        ++object_index_;
        return;
    }
    const Transform xf = n.has("transform") ? read_transform(n.at("transform")) : Transform();
    std::vector<Transform> steps; // the transform at each motion step (shutter open)
    if (!step_docs_.empty()) {
        for (size_t k = 0; k < step_docs_.size(); ++k) {
            const JsonNode sn = at_step(k, "objects", object_index_);
            steps.push_back(sn.has("transform") ? read_transform(sn.at("transform")) : Transform());
        }
        o.motion = Motion::relative(steps, xf);
        for (size_t k = 0; k < steps.size() && o.motion.moves(); ++k) {
            float unused;
            const bool sphere = n.has("shape") && n.at("shape").has("type") &&
                                n.at("shape").at("type").raw() == "sphere";
            if (sphere && !steps[k].is_similarity(&unused))
                n.at("transform")
                    .fail("a sphere's transform must not scale non-uniformly at any motion step");
        }
    }
    if (n.has("shape") == n.has("medium"))
        n.fail("an object has exactly one of 'shape' or 'medium'");
    const std::vector<Transform> instances =
        n.has("instances") ? read_instances(n.at("instances")) : std::vector<Transform>{};
    for (const Transform& t : instances) {
        o.instances.push_back(t.matrix());
        o.instance_inverse.push_back(t.inverse().matrix());
    }

    if (auto sh = n.get("shape")) {
        o.kind = ObjectKind::Surface;
        o.material = material_ref(n.at("material"));
        const std::string type = sh->at("type").string();
        if (type == "quad" || type == "box") {
            sh->allow({"type"});
            o.mesh = std::make_unique<TriangleMesh>(type == "quad" ? make_quad() : make_box());
        } else if (type == "mesh") {
            sh->allow({"type", "file", "motion_files"});
            const std::string file = resolve(sh->at("file"));
            try {
                o.mesh = std::make_unique<TriangleMesh>(
                    options_.layout_only ? make_box()
                                         : load_mesh_file(file, asset_name(sh->at("file"))));
            } catch (const std::runtime_error& e) {
                sh->at("file").fail(e.what());
            } catch (const std::bad_alloc&) {
                sh->at("file").fail(file + ": " + kOutOfMemory);
            }
            if (auto mf = sh->get("motion_files"); mf && !steps.empty() && !options_.layout_only) {
                read_deformation(*mf, steps, *o.mesh);
                o.motion = Motion(); // the step vertices hold the object's motion too
            }
        } else if (type == "curves") {
            sh->allow({"type", "file", "style"});
            const std::string style = sh->string_or("style", "round");
            if (style != "round" && style != "flat")
                sh->at("style").fail("unknown curve style '" + style + "'; allowed: round, flat");
            const std::string file = resolve(sh->at("file"));
            const CurveStyle cs = style == "flat" ? CurveStyle::Flat : CurveStyle::Round;
            try {
                // Layout only: a one-segment stand-in, the file is not read.
                o.curves = std::make_unique<CurveSet>(
                    options_.layout_only
                        ? parse_curves("umbra-curves 1\n0 0 0 1 0 1 0 1\n", "stand-in", cs)
                        : load_curves_file(file, cs));
            } catch (const std::runtime_error& e) {
                sh->at("file").fail(e.what());
            } catch (const std::bad_alloc&) {
                sh->at("file").fail(file + ": " + kOutOfMemory);
            }
            o.curves->transform(xf);
            const Material& mat = scene_->materials[size_t(o.material)];
            if (!is_black(mat.emission)) n.at("material").fail("curves cannot be emissive");
            if (mat.alpha < 1 ||
                has_input(scene_->material_textures[size_t(o.material)], MaterialInput::Alpha))
                n.at("material").fail("curves cannot be cut out (alpha); thin them instead");
            if (o.motion.moves())
                n.at("transform").fail("curves cannot move within the shutter (not supported)");
        } else if (type == "sphere") {
            sh->allow({"type", "radius", "center"});
            float s = 1;
            if (!xf.is_similarity(&s))
                n.at("transform")
                    .fail("a sphere's transform must not scale non-uniformly; use a mesh");
            o.is_sphere = true;
            o.sphere.center = xf.point(sh->has("center") ? sh->at("center").vec3() : Vec3(0.0f));
            o.sphere.axis_x = normalize(xf.vector(Vec3(1, 0, 0)));
            o.sphere.axis_y = normalize(xf.vector(Vec3(0, 1, 0)));
            o.sphere.axis_z = normalize(xf.vector(Vec3(0, 0, 1)));
            o.sphere.radius = float(sh->number_or("radius", 1, 1e-6, 1e9)) * s;
            if (!is_black(scene_->materials[o.material].emission))
                n.at("material").fail("emissive spheres are not supported; use a mesh");
        } else {
            sh->at("type").fail("unknown shape type '" + type +
                                "'; allowed: quad, box, sphere, mesh, curves");
        }
        if (o.instanced()) {
            if (o.is_sphere) sh->at("type").fail("a sphere cannot be instanced; instance a mesh");
            if (o.mesh && o.mesh->deforms())
                sh->at("motion_files").fail("an instanced mesh cannot deform (not supported)");
            if (!is_black(scene_->materials[size_t(o.material)].emission))
                n.at("material")
                    .fail("an instanced object cannot be emissive (its light would be sampled "
                          "once per instance); write the emitters out");
            if (o.motion.moves())
                n.at("transform")
                    .fail("an instanced surface cannot move within the shutter (not supported)");
        }
        if (o.mesh) o.mesh->transform(xf);
        const auto& tex = scene_->material_textures[size_t(o.material)];
        if (o.mesh && !o.mesh->has_uvs() && !tex.empty() && !options_.layout_only)
            n.at("material")
                .fail("object '" + o.name + "' has a textured material (" +
                      input_name(tex.front().input) + ") but its mesh has no texture coordinates");
    } else {
        if (n.has("material")) n.at("material").fail("a medium object has no material");
        const JsonNode m = n.at("medium");
        o.kind = ObjectKind::Medium;
        const std::string type = m.at("type").string();
        std::unique_ptr<Medium> med;
        std::shared_ptr<Medium> shared;
        Mat4 share; // maps the shared medium as built to this object's placement
        if (type == "vdb" && m.has("file") && m.at("file").is_string()) {
            const std::string key = asset_name(m.at("file")) + "\n" + m.raw().dump();
            if (const auto it = loaded_vdbs_.find(key); it != loaded_vdbs_.end()) {
                shared = it->second.first;
                share = (xf * it->second.second.inverse()).matrix();
            }
        }
        if (shared) {
            // The same grids with the same settings: loaded once.
        } else if (type == "homogeneous") {
            m.allow({"type", "density", "sigma_a", "sigma_s", "albedo", "g", "bounds"});
            Rgb chroma(1.0f), albedo(1.0f);
            const float sigma_t = read_extinction(m, "density", &chroma, &albedo);
            const std::string bounds_type =
                m.has("bounds") ? m.at("bounds").at("type").string() : "box";
            if (bounds_type == "box") {
                if (m.has("bounds")) m.at("bounds").allow({"type"});
                med = std::make_unique<HomogeneousBoxMedium>(sigma_t, xf);
            } else if (bounds_type == "mesh") {
                const JsonNode b = m.at("bounds");
                b.allow({"type", "file"});
                const std::string file = resolve(b.at("file"));
                TriangleMesh mesh;
                try {
                    mesh = options_.layout_only ? make_box()
                                                : load_mesh_file(file, asset_name(b.at("file")));
                } catch (const std::runtime_error& e) {
                    b.at("file").fail(e.what());
                } catch (const std::bad_alloc&) {
                    b.at("file").fail(file + ": " + kOutOfMemory);
                }
                if (const size_t open = count_open_edges(mesh))
                    b.at("file").fail(file + ": medium bounds must be a closed mesh (" +
                                      std::to_string(open) + " open edges)");
                mesh.transform(xf);
                med = std::make_unique<HomogeneousMeshMedium>(sigma_t, std::move(mesh));
            } else {
                m.at("bounds").at("type").fail("unknown bounds type '" + bounds_type +
                                               "'; allowed: box, mesh");
            }
            med->albedo = albedo;
            med->chroma = chroma;
        } else if (type == "vdb") {
            m.allow({"type", "file", "grid", "density_scale", "sigma_a", "sigma_s", "albedo", "g",
                     "emission_grid", "emission_scale", "temperature_grid", "temperature_scale",
                     "temperature_offset", "blackbody_intensity", "blackbody_tint", "color_grid",
                     "color_premultiplied", "velocity_grid", "velocity_scale"});
            Rgb chroma(1.0f), albedo(1.0f);
            const float scale = read_extinction(m, "density_scale", &chroma, &albedo);
            VdbExtraGrids extra;
            extra.emission = m.string_or("emission_grid", "");
            extra.emission_scale = m.color_or("emission_scale", Rgb(1.0f), 0, 1e9);
            extra.temperature = m.string_or("temperature_grid", "");
            extra.temperature_scale = float(m.number_or("temperature_scale", 1, 0, 1e6));
            extra.temperature_offset = float(m.number_or("temperature_offset", 0, -1e6, 1e6));
            extra.blackbody_intensity = float(m.number_or("blackbody_intensity", 1, 0, 1e3));
            extra.blackbody_tint = m.color_or("blackbody_tint", Rgb(1.0f), 0, 1e3);
            extra.color = m.string_or("color_grid", "");
            extra.color_premultiplied = m.boolean_or("color_premultiplied", false);
            for (const char* k : {"emission_scale"})
                if (m.has(k) && extra.emission.empty())
                    m.at(k).fail(std::string(k) + " goes with emission_grid");
            for (const char* k : {"temperature_scale", "temperature_offset", "blackbody_intensity",
                                  "blackbody_tint"})
                if (m.has(k) && extra.temperature.empty())
                    m.at(k).fail(std::string(k) + " goes with temperature_grid");
            if (m.has("color_premultiplied") && extra.color.empty())
                m.at("color_premultiplied").fail("color_premultiplied goes with color_grid");
            extra.velocity = m.string_or("velocity_grid", "");
            {
                // A number, or one per axis of the file (docs/scene-format.md, "vdb").
                const Rgb k = m.color_or("velocity_scale", Rgb(1.0f), 0, 1e6);
                extra.velocity_scale = Vec3(k[0], k[1], k[2]);
            }
            if (m.has("velocity_scale") && extra.velocity.empty())
                m.at("velocity_scale").fail("velocity_scale goes with velocity_grid");
            extra.shutter = scene_->settings.shutter;
            extra.fps = scene_->settings.fps;
            const std::string file = resolve(m.at("file"));
            try {
                if (options_.layout_only)
                    med = std::make_unique<HomogeneousBoxMedium>(0.0f, xf);
                else
                    med = std::make_unique<VdbMedium>(file, m.string_or("grid", "density"), scale,
                                                      xf, extra);
            } catch (const std::runtime_error& e) {
                m.at("file").fail(e.what());
            } catch (const std::bad_alloc&) {
                m.at("file").fail(file + ": " + kOutOfMemory);
            }
            med->albedo = albedo;
            med->chroma = chroma;
        } else {
            m.at("type").fail("unknown medium type '" + type + "'; allowed: homogeneous, vdb");
        }
        if (!shared) {
            med->g = float(m.number_or("g", 0, -0.99, 0.99));
            shared = std::move(med);
            if (type == "vdb")
                loaded_vdbs_[asset_name(m.at("file")) + "\n" + m.raw().dump()] = {shared, xf};
        }
        o.medium = int(scene_->media.size());
        // One entry per instance, all sharing the medium.
        const size_t count = o.instanced() ? o.instances.size() : 1;
        if (scene_->media.size() + count > 64)
            (o.instanced() ? n.at("instances") : n)
                .fail("a scene has at most 64 media, each instance of a medium counting as one (" +
                      std::to_string(scene_->media.size() + count) + " here)");
        for (size_t k = 0; k < count; ++k) {
            scene_->media.push_back(shared);
            scene_->medium_object.push_back(int(scene_->objects.size()));
            scene_->medium_share.push_back(share);
            scene_->medium_instance.push_back(o.instanced() ? o.instances[k] : Mat4());
        }
    }
    scene_->objects.push_back(std::move(o));
    ++object_index_;
}

void Loader::read_light(const JsonNode& n) {
    n.expect_object();
    Light l;
    const std::string type = n.at("type").string();
    l.name = n.string_or("name", type + std::to_string(scene_->lights.size()));
    claim_name(n.has("name") ? n.at("name") : n, l.name);
    if (type == "point") {
        n.allow({"name", "visible", "type", "position", "intensity"});
        l.type = LightType::Point;
        l.position = n.at("position").vec3();
        l.intensity = n.at("intensity").color(0, 1e12);
    } else if (type == "spot") {
        n.allow({"name", "visible", "type", "position", "target", "intensity", "cone_angle",
                 "falloff_angle", "blender_blend"});
        l.type = LightType::Spot;
        l.position = n.at("position").vec3();
        const Vec3 target = n.at("target").vec3();
        if (length(target - l.position) == 0) n.at("target").fail("target coincides with position");
        l.direction = normalize(target - l.position);
        l.intensity = n.at("intensity").color(0, 1e12);
        const float cone = float(n.number_or("cone_angle", 30, 0.01, 90));
        const float falloff = float(n.number_or("falloff_angle", 5, 0, cone));
        l.cos_outer = std::cos(cone * kPi / 180);
        l.cos_inner = std::cos((cone - falloff) * kPi / 180);
        if (auto b = n.get("blender_blend")) {
            if (n.has("falloff_angle"))
                b->fail("give falloff_angle (Umbra's edge) or blender_blend (Blender's), not both");
            l.blender_spot = true;
            l.blender_smooth = (1 - l.cos_outer) * float(b->number(0, 1));
        }
    } else if (type == "directional") {
        n.allow({"name", "visible", "type", "direction", "irradiance", "angle"});
        l.type = LightType::Directional;
        l.tan_half_angle = std::tan(float(n.number_or("angle", 0, 0, 90)) * 0.5f * kPi / 180);
        const Vec3 d = n.at("direction").vec3();
        if (length(d) == 0) n.at("direction").fail("direction must be non-zero");
        l.direction = normalize(d);
        l.intensity = n.at("irradiance").color(0, 1e12);
    } else if (type == "environment") {
        n.allow({"name", "visible", "type", "radiance", "file", "scale", "transform"});
        if (scene_->environment >= 0) n.fail("only one environment light is allowed");
        if (n.has("file")) {
            if (n.has("radiance")) n.fail("give radiance (constant) or file (image), not both");
            l.type =
                options_.layout_only ? LightType::ConstantEnvironment : LightType::ImageEnvironment;
            const std::string file = resolve(n.at("file"));
            try {
                if (!options_.layout_only) l.image = load_environment_exr(file);
            } catch (const std::runtime_error& e) {
                n.at("file").fail(e.what());
            } catch (const std::bad_alloc&) {
                n.at("file").fail(file + ": " + kOutOfMemory);
            }
            l.radiance = n.color_or("scale", Rgb(1.0f), 0, 1e9);
            if (n.has("transform")) {
                const Transform xf = read_transform(n.at("transform"));
                // Light sampling maps image texels to directions through this transform: only
                // a rotation (and a uniform scale, which normalising undoes) keeps the
                // solid-angle pdf; shear or non-uniform scale would need its Jacobian.
                float unused;
                if (!xf.is_similarity(&unused))
                    n.at("transform")
                        .fail("an environment's transform must be a rotation (a "
                              "uniform scale is allowed); this one shears or scales "
                              "non-uniformly");
                l.world_to_env = xf.inverse();
            }
        } else {
            if (n.has("scale") || n.has("transform"))
                n.fail("scale and transform go with an image environment (file)");
            l.type = LightType::ConstantEnvironment;
            l.radiance = n.at("radiance").color(0, 1e9);
        }
        scene_->environment = int(scene_->lights.size());
    } else {
        n.at("type").fail("unknown light type '" + type +
                          "'; allowed: point, spot, directional, environment (area lights are "
                          "objects with an emission material)");
    }
    if (!n.boolean_or("visible", true)) {
        // Hidden on this frame: the light stays in the list (split_by_light's layers are named
        // by it) but emits nothing.
        l.intensity = Rgb(0.0f);
        l.radiance = Rgb(0.0f);
    }
    if (!step_docs_.empty() && l.is_delta()) {
        // Placement at each motion step; a light that stays put keeps no motion.
        bool moves = false;
        for (size_t k = 0; k < step_docs_.size(); ++k) {
            const JsonNode sn = at_step(k, "lights", light_index_);
            Vec3 pos = l.position, dir = l.direction;
            if (l.type != LightType::Directional) pos = sn.at("position").vec3();
            if (l.type == LightType::Spot) {
                const Vec3 to = sn.at("target").vec3() - pos;
                if (length(to) == 0) sn.at("target").fail("target coincides with position");
                dir = normalize(to);
            } else if (l.type == LightType::Directional) {
                const Vec3 d = sn.at("direction").vec3();
                if (length(d) == 0) sn.at("direction").fail("direction must be non-zero");
                dir = normalize(d);
            }
            l.motion_position.push_back(pos);
            l.motion_direction.push_back(dir);
            auto same = [](const Vec3& a, const Vec3& b) {
                return a.x == b.x && a.y == b.y && a.z == b.z;
            };
            moves = moves || !same(pos, l.position) || !same(dir, l.direction);
        }
        if (!moves) l.motion_position.clear(), l.motion_direction.clear();
    }
    ++light_index_;
    scene_->lights.push_back(std::move(l));
}

void Loader::read_shadow_layers(const JsonNode& n) {
    n.allow({"casters", "skip_probability", "max_order", "catchers", "no_self_shadow",
             "prune_threshold", "bootstrap_spp", "aovs", "split", "caster_events"});
    ShadowLayerSettings& sl = scene_->shadow_layers;
    sl.prune_threshold = float(n.number_or("prune_threshold", 0, 0, 1));
    sl.bootstrap_spp = n.integer_or("bootstrap_spp", 0, 0, 1 << 16);
    auto names = [&](const char* key, std::vector<std::pair<std::string, std::string>>& out) {
        if (auto a = n.get(key)) {
            a->expect_array();
            for (size_t i = 0; i < a->size(); ++i)
                out.push_back({(*a)[i].string(), (*a)[i].path()});
        }
    };
    names("catchers", catcher_names_);
    names("no_self_shadow", no_self_shadow_names_);
    if (auto a = n.get("split")) {
        a->expect_array();
        for (size_t i = 0; i < a->size(); ++i) {
            const std::string v = (*a)[i].string();
            if (v == "light")
                sl.split_by_light = true;
            else if (v == "direct_indirect")
                sl.split_direct_indirect = true;
            else
                (*a)[i].fail("unknown split '" + v + "'; allowed: light, direct_indirect");
        }
    }
    if (auto a = n.get("aovs")) {
        a->expect_array();
        for (size_t i = 0; i < a->size(); ++i) {
            const std::string v = (*a)[i].string();
            if (v == "shadow_ratio")
                sl.aovs.shadow_ratio = true;
            else if (v == "scattered")
                sl.aovs.scattered = true;
            else if (v == "zero_radiance")
                sl.aovs.zero_radiance = true;
            else
                (*a)[i].fail("unknown AOV '" + v +
                             "'; allowed: shadow_ratio, scattered, zero_radiance");
        }
    }
    if (auto e = n.get("caster_events")) {
        const std::string v = e->string();
        if (v == "auto")
            sl.caster_events = CasterEvents::Auto;
        else if (v == "split")
            sl.caster_events = CasterEvents::Split;
        else if (v == "choose")
            sl.caster_events = CasterEvents::Choose;
        else if (v == "light_first")
            sl.caster_events = CasterEvents::LightFirst;
        else
            e->fail("unknown caster_events '" + v + "'; allowed: auto, split, light_first, choose");
    }
    const float p = float(n.number_or("skip_probability", 0.5, 0.01, 0.99));
    scene_->shadow_layers.max_order = n.integer_or("max_order", 0, 0, kMaxCasters);
    if (auto cs = n.get("casters")) {
        cs->expect_array();
        if (cs->size() > size_t(kMaxCasters))
            cs->fail("at most " + std::to_string(kMaxCasters) + " casters are supported");
        for (size_t i = 0; i < cs->size(); ++i) {
            const JsonNode c = (*cs)[i];
            if (c.is_string()) {
                casters_.push_back({c.string(), c.path(), p});
            } else {
                c.allow({"name", "skip_probability"});
                casters_.push_back({c.at("name").string(), c.path(),
                                    float(c.number_or("skip_probability", p, 0.01, 0.99))});
            }
        }
    }
}

void Loader::apply_edits() {
    auto find = [&](const std::string& name, const char* option) {
        const int i = scene_->find_object(name);
        if (i < 0)
            throw SceneError(name_ + ": " + option + " " + name + ": no object of that name");
        return i;
    };
    for (const std::string& name : edits_.black) {
        const int index = find(name, "--black");
        SceneObject& o = scene_->objects[size_t(index)];
        if (o.hidden) continue; // nothing of it is on this frame
        if (o.kind == ObjectKind::Surface) {
            // Purely absorbing: no reflection, no emission; it still occludes, with its own
            // coverage (alpha and alpha texture), so a cut-out stays cut out.
            Material black;
            black.type = MaterialType::Diffuse;
            black.albedo = Rgb(0.0f);
            black.alpha = scene_->materials[o.material].alpha;
            std::vector<TextureBinding> coverage;
            for (const TextureBinding& b : scene_->material_textures[o.material])
                if (b.input == MaterialInput::Alpha) coverage.push_back(b);
            o.material = add_material(black, std::move(coverage));
        } else {
            // sigma_s = 0, same sigma_t, and no emission: black, not removed. A view, since
            // the medium may be shared with objects that stay as they are.
            for (size_t m = 0; m < scene_->media.size(); ++m)
                if (scene_->medium_object[m] == index)
                    scene_->media[m] = std::make_shared<BlackMedium>(scene_->media[m]);
        }
    }
    for (const std::string& name : edits_.remove) {
        const int i = find(name, "--remove");
        const SceneObject& o = scene_->objects[i];
        if (o.kind == ObjectKind::Medium) {
            // Every instance's entry goes; the others' first entries are found again below.
            for (size_t m = scene_->media.size(); m-- > 0;) {
                if (scene_->medium_object[m] != i) continue;
                scene_->media.erase(scene_->media.begin() + long(m));
                scene_->medium_object.erase(scene_->medium_object.begin() + long(m));
                scene_->medium_share.erase(scene_->medium_share.begin() + long(m));
                scene_->medium_instance.erase(scene_->medium_instance.begin() + long(m));
            }
        }
        scene_->objects.erase(scene_->objects.begin() + i);
        // A removed object is no caster any more: `--remove smoke` is the reference render.
        std::erase_if(casters_, [&](const CasterRef& c) { return c.name == name; });
        std::erase_if(catcher_names_, [&](const auto& c) { return c.first == name; });
        std::erase_if(no_self_shadow_names_, [&](const auto& c) { return c.first == name; });
        for (int& mo : scene_->medium_object)
            if (mo > i) --mo;
        for (SceneObject& other : scene_->objects) other.medium = -1;
        for (size_t m = scene_->media.size(); m-- > 0;)
            scene_->objects[size_t(scene_->medium_object[m])].medium = int(m);
    }
    if (edits_.override_casters) {
        casters_.clear();
        const float p = 0.5f;
        for (const std::string& c : edits_.casters) casters_.push_back({c, "--casters", p});
    }
}

void Loader::resolve_casters() {
    ShadowLayerSettings& sl = scene_->shadow_layers;
    for (const CasterRef& c : casters_) {
        const int i = scene_->find_object(c.name);
        const std::string where = c.path == "--casters" ? "--casters" : c.path;
        if (i < 0) throw SceneError(name_ + ": " + where + ": no object named '" + c.name + "'");
        if (std::find(sl.casters.begin(), sl.casters.end(), i) != sl.casters.end())
            throw SceneError(name_ + ": " + where + ": caster '" + c.name + "' is listed twice");
        sl.casters.push_back(i);
        sl.skip_probability.push_back(c.skip_probability);
    }
    for (const auto& [name, path] : catcher_names_) {
        const int i = scene_->find_object(name);
        if (i < 0) throw SceneError(name_ + ": " + path + ": no object named '" + name + "'");
        sl.catchers.push_back(i);
    }
    for (const auto& [name, path] : no_self_shadow_names_) {
        const int i = scene_->find_object(name);
        const auto it = std::find(sl.casters.begin(), sl.casters.end(), i);
        if (i < 0) throw SceneError(name_ + ": " + path + ": no object named '" + name + "'");
        if (it == sl.casters.end())
            throw SceneError(name_ + ": " + path + ": '" + name + "' is not a caster");
        sl.no_self_shadow |= 1u << (it - sl.casters.begin());
    }
    if (sl.casters.size() > size_t(kMaxCasters))
        throw SceneError(name_ + ": at most " + std::to_string(kMaxCasters) +
                         " casters are supported");
    if (sl.casters.size() > size_t(kMaxDenseCasters) && (sl.max_order == 0 || sl.max_order > 3))
        throw SceneError(name_ + ": shadow_layers: " + std::to_string(sl.casters.size()) +
                         " casters need shadow_layers.max_order of at most 3 (at most " +
                         std::to_string(kMaxDenseCasters) + " casters for every layer)");
}

std::unique_ptr<Scene> Loader::load(const json& source) {
    scene_ = std::make_unique<Scene>();
    scene_->path = name_;
    const FrameRange range = read_frame_range(source, name_);
    frame_ = options_.frame == LoadOptions::kFirstFrame ? range.first : options_.frame;
    if (range.declared && (frame_ < range.first || frame_ > range.last))
        throw SceneError(name_ + ": render.frames: frame " + std::to_string(frame_) +
                         " is outside the scene's range " + std::to_string(range.first) + "-" +
                         std::to_string(range.last));
    scene_->frame = frame_;
    scene_->frames = range;
    const json doc = resolve_keyframes(source, frame_, name_);
    {
        // The shutter is read first: with it open, the document is also resolved at each motion
        // step's time, for what moves (read_camera, read_object, read_light).
        const JsonNode root(doc, "", name_);
        if (root.is_object() && root.has("render")) read_render(root.at("render"));
        const RenderSettings& s = scene_->settings;
        if (s.shutter.is_open())
            for (int k = 0; k < s.motion_steps; ++k)
                step_docs_.push_back(resolve_keyframes(
                    source,
                    double(frame_) +
                        double(s.shutter.frame_offset(float(k) / float(s.motion_steps - 1))),
                    name_));
    }
    const JsonNode root(doc, "", name_);
    root.expect_object();
    root.allow({"render", "camera", "materials", "objects", "lights", "shadow_layers", "umbra"});
    if (auto r = root.get("render")) read_render(*r);
    read_camera(root.at("camera"));
    if (auto ms = root.get("materials")) {
        ms->expect_object();
        for (auto it = ms->raw().begin(); it != ms->raw().end(); ++it) {
            const JsonNode m(it.value(), "materials." + it.key(), name_);
            std::vector<TextureBinding> tex;
            const Material mat = read_material(m, &tex);
            material_names_[it.key()] = add_material(mat, std::move(tex));
        }
    }
    const JsonNode objs = root.at("objects");
    objs.expect_array();
    for (size_t i = 0; i < objs.size(); ++i) read_object(objs[i]);
    if (auto ls = root.get("lights")) {
        ls->expect_array();
        for (size_t i = 0; i < ls->size(); ++i) read_light((*ls)[i]);
    }
    if (auto sl = root.get("shadow_layers")) read_shadow_layers(*sl);
    apply_edits();
    resolve_casters();
    if (!scene_->textures.empty() && !options_.layout_only)
        TextureCache::instance().set_memory_limit_mb(scene_->settings.texture_cache_mb);
    scene_->finalize();
    if (scene_->lights.empty())
        root.fail("the scene has no light (no emissive object, point/spot/directional or "
                  "environment light)");
    return std::move(scene_);
}

std::string describe_parse_error(const std::string& text, const json::parse_error& e) {
    // Turn the byte offset into line:column, which is what an editor shows.
    size_t line = 1, col = 1;
    const size_t end = std::min<size_t>(e.byte ? e.byte - 1 : 0, text.size());
    for (size_t i = 0; i < end; ++i) {
        if (text[i] == '\n')
            ++line, col = 1;
        else
            ++col;
    }
    std::string what = e.what();
    const auto pos = what.find("syntax error");
    if (pos != std::string::npos) what = what.substr(pos);
    return std::to_string(line) + ":" + std::to_string(col) + ": not valid JSON: " + what;
}

} // namespace

json parse_scene_text(const std::string& text, const std::string& name) {
    try {
        return json::parse(text);
    } catch (const json::parse_error& e) {
        throw SceneError(name + ":" + describe_parse_error(text, e));
    } catch (const json::exception& e) {
        // e.g. a number too large for a double
        std::string what = e.what();
        const auto pos = what.find("] ");
        throw SceneError(
            name + ": not valid JSON: " + (pos == std::string::npos ? what : what.substr(pos + 2)));
    }
}

std::unique_ptr<Scene> load_scene_from_string(const std::string& text, const std::string& name,
                                              const std::string& base_dir, const SceneEdits& edits,
                                              const LoadOptions& options) {
    const json doc = parse_scene_text(text, name);
    if (!options.assets) return Loader(name, base_dir, edits, options).load(doc);
    try {
        return Loader(name, base_dir, edits, options).load(doc);
    } catch (const SceneError& e) {
        // Readers name the file they read, which on the farm is a content-addressed blob:
        // say the asset's name instead, as the user wrote it.
        throw SceneError(name_assets_in(e.what(), *options.assets));
    }
}

std::string name_assets_in(std::string message, const std::map<std::string, std::string>& assets) {
    for (const auto& [name, path] : assets) {
        if (path.empty()) continue;
        for (size_t at = message.find(path); at != std::string::npos;
             at = message.find(path, at + name.size()))
            message.replace(at, path.size(), name);
    }
    return message;
}

std::vector<std::string> split_names(const std::string& list) {
    std::vector<std::string> out;
    std::string cur;
    for (char c : list + ",") {
        if (c != ',') {
            cur += c;
            continue;
        }
        if (!cur.empty()) out.push_back(cur);
        cur.clear();
    }
    return out;
}

std::string read_text_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw SceneError(path + ": cannot open file");
    std::stringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw SceneError(path + ": read error");
    return ss.str();
}

std::unique_ptr<Scene> load_scene(const std::string& path, const SceneEdits& edits,
                                  const LoadOptions& options) {
    const std::string name = options.display_name.empty() ? path : options.display_name;
    std::string text;
    try {
        text = read_text_file(path);
    } catch (const SceneError&) {
        throw SceneError(name + ": cannot open scene file");
    }
    const std::string base = fs::path(path).parent_path().string();
    return load_scene_from_string(text, name, base.empty() ? "." : base, edits, options);
}

} // namespace umbra
