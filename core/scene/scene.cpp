#include "core/scene/scene.h"

#include "core/scene/surface_coverage.h"

namespace umbra {

int Scene::find_object(const std::string& name) const {
    for (size_t i = 0; i < objects.size(); ++i)
        if (objects[i].name == name) return int(i);
    return -1;
}

void Scene::update_layer_layout() {
    split_names.clear();
    const std::vector<std::string> by_light = [&] {
        std::vector<std::string> v;
        if (!shadow_layers.split_by_light) return std::vector<std::string>{""};
        for (const Light& l : lights) v.push_back(l.name);
        return v;
    }();
    for (const std::string& l : by_light) {
        if (shadow_layers.split_direct_indirect) {
            split_names.push_back(l.empty() ? "direct" : l + "_direct");
            split_names.push_back(l.empty() ? "indirect" : l + "_indirect");
        } else {
            split_names.push_back(l);
        }
    }
    layer_layout =
        LayerLayout(int(shadow_layers.casters.size()), shadow_layers.max_order, shadow_layers.aovs,
                    shadow_layers.disabled_layers, int(split_names.size()));
}

namespace {
bool is_identity(const Mat4& m) {
    return m.m == Mat4().m;
}
} // namespace

Motion Scene::medium_motion(size_t m) const {
    const Motion& own = objects[size_t(medium_object[m])].motion;
    const Mat4& share = m < medium_share.size() ? medium_share[m] : Mat4();
    const Mat4& inst = m < medium_instance.size() ? medium_instance[m] : Mat4();
    if (is_identity(share) && is_identity(inst)) return own;
    // World at step k = instance * (the object's motion at k) * share (scene.h).
    Motion out;
    if (own.moves())
        for (const Mat4& step : own.steps) out.steps.push_back(inst * step * share);
    else
        out.steps = {inst * share, inst * share};
    return out;
}

void Scene::finalize() {
    for (SceneObject& o : objects) o.caster = -1;
    for (size_t c = 0; c < shadow_layers.casters.size(); ++c)
        objects[shadow_layers.casters[c]].caster = int(c);
    accel = std::make_unique<Accel>();
    coverages.clear();
    for (size_t i = 0; i < objects.size(); ++i) {
        SceneObject& o = objects[i];
        if (o.kind != ObjectKind::Surface || o.hidden) continue;
        const SurfaceCoverage* coverage = nullptr;
        if (needs_coverage(*this, int(i))) {
            coverages.push_back(std::make_unique<MaterialCoverage>(*this, int(i)));
            coverage = coverages.back().get();
        }
        if (o.curves)
            accel->add_curves(*o.curves, int(i), o.caster, o.instanced() ? &o.instances : nullptr);
        else if (o.instanced())
            accel->add_instanced_mesh(*o.mesh, o.instances, int(i), o.caster, coverage);
        else if (o.is_sphere)
            accel->add_sphere(o.sphere, int(i), o.caster, coverage, &o.motion);
        else
            accel->add_mesh(*o.mesh, int(i), o.caster, coverage, &o.motion);
        const Material& m = materials[o.material];
        // A textured emission is gathered by paths only (a light's sampling would need the
        // texture's distribution over the surface).
        const bool emits =
            (m.type == MaterialType::Emission || m.type == MaterialType::Principled) &&
            !is_black(m.emission) &&
            !has_input(material_textures[o.material], MaterialInput::Emission);
        if (emits && o.mesh) { // the loader refuses emissive spheres, curves and instances
            Light l;
            l.type = LightType::Area;
            l.name = o.name;
            l.object = int(i);
            l.mesh = o.mesh.get();
            l.emission = m.emission;
            l.two_sided = m.two_sided;
            l.motion = &o.motion; // objects are not moved once the scene is finalized
            prepare_area_light(l);
            o.area_light = int(lights.size());
            lights.push_back(std::move(l));
        }
    }
    accel->commit();

    update_layer_layout();
    for (SceneObject& o : objects) o.catcher = false;
    for (int c : shadow_layers.catchers) objects[c].catcher = true;
    medium_caster.assign(media.size(), -1);
    medium_catcher.assign(media.size(), 0);
    for (size_t m = 0; m < media.size(); ++m) {
        medium_caster[m] = objects[medium_object[m]].caster;
        medium_catcher[m] = objects[medium_object[m]].catcher;
    }
    std::vector<const Medium*> ms;
    std::vector<Motion> motion;
    for (size_t m = 0; m < media.size(); ++m) {
        ms.push_back(media[m].get());
        motion.push_back(medium_motion(m));
    }
    medium_set =
        std::make_unique<MediumSet>(std::move(ms), std::move(motion), settings.control_extinction);
    environment = -1;
    for (size_t i = 0; i < lights.size(); ++i) {
        if (lights[i].is_environment()) environment = int(i);
        lights[i].solid_angle_sampling = settings.solid_angle_area_lights;
    }
    light_sampler = LightSampler(lights, accel->bounds(), settings.light_selection);
}

} // namespace umbra
