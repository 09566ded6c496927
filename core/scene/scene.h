#pragma once
// A validated, ready-to-render scene: everything the integrator needs, in world space.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/camera/camera.h"
#include "core/film/filter.h"
#include "core/film/layer_layout.h"
#include "core/geometry/accel.h"
#include "core/lights/light.h"
#include "core/lights/light_sampler.h"
#include "core/materials/material.h"
#include "core/math/motion.h"
#include "core/media/medium.h"
#include "core/media/tracking.h"
#include "core/sampling/sampler.h"
#include "core/scene/sequence.h"
#include "core/textures/material_textures.h"

namespace umbra {

// How light is gathered at a vertex: both strategies combined by MIS (the default), or one alone
// (light sampling only / BSDF and phase sampling only). One alone is for checking that the two
// estimate the same integral (docs/estimator.md §7), never for production.
enum class DirectLighting { Mis, LightOnly, BsdfOnly };

struct RenderSettings {
    Shutter shutter;      // render.shutter, frames relative to the frame
    int motion_steps = 2; // times over the shutter at which motion is sampled
    float fps = 24;       // frames per second: velocity grids are per second
    int spp = 16;
    int max_depth = 8; // scattering events (surface or medium), not null collisions
    int rr_depth = 3;  // Russian roulette starts after this many events
    // Russian roulette spares paths whose throughput is at least this (render.rr_threshold;
    // 1 is the classic rule, which puts every path whose throughput fell at risk).
    float rr_threshold = 0.5f;
    uint64_t seed = 0;
    FilterType filter = FilterType::Gaussian;
    float filter_radius = 1.5f; // pixels (box: half-width)
    DirectLighting direct_lighting = DirectLighting::Mis;
    LightSelection light_selection = LightSelection::Auto;
    int sobol_dimensions = int(kDefaultSobolDimensions); // render.sobol_dimensions
    bool solid_angle_area_lights = false; // render.area_light_sampling "solid_angle" (or "area")
    // render.medium_light_sampling "equiangular" (true) or "distance": equiangular sampling of
    // point, spot and area lights along homogeneous media, by MIS with distance sampling.
    bool equiangular = true;
    // render.control_extinction "minorant" (true) or "none": heterogeneous media's minorants
    // as control extinctions (residual ratio tracking, decomposition tracking; tracking.h).
    bool control_extinction = true;
    double texture_cache_mb = 1024; // the texture cache's memory bound (TextureCache)
};

// How a path goes on at its first event with a FRESH caster (docs/estimator.md §2.2).
enum class CasterEvents { Auto, Choose, Split, LightFirst };

// docs/estimator.md: which objects are shadow casters and how layers are formed.
struct ShadowLayerSettings {
    std::vector<int> casters;            // object indices, in caster order
    std::vector<float> skip_probability; // per caster, in (0, 1)
    int max_order = 0;                   // 0: every order
    std::vector<int> catchers;           // object indices; empty: measure over the sensor
    uint32_t no_self_shadow = 0;         // caster bit mask
    float prune_threshold = 0;           // relative to the main image's energy; 0: off
    int bootstrap_spp = 0;               // 0: no bootstrap pass
    AovSettings aovs;
    bool split_by_light = false;        // a layer per light (DVP19's optional axes)
    bool split_direct_indirect = false; // a layer for light reaching the first vertex, and the rest
    std::vector<uint32_t> disabled_layers; // set by a bootstrap pass
    // shadow_layers.caster_events (docs/estimator.md §2.2).
    CasterEvents caster_events = CasterEvents::Auto;
};

enum class ObjectKind { Surface, Medium };

struct SceneObject {
    std::string name;
    ObjectKind kind = ObjectKind::Surface;
    int material = -1; // surfaces
    int medium = -1;   // media: index into Scene::media (an instanced medium's first instance)
    // Triangle surfaces and curves, in world space; for an instanced object, in the space its
    // instances place (the object's own transform already applied).
    std::unique_ptr<TriangleMesh> mesh;
    std::unique_ptr<CurveSet> curves;
    // Instances: world from object, and back. Empty: the object stands once, as it is.
    std::vector<Mat4> instances, instance_inverse;
    bool instanced() const { return !instances.empty(); }
    bool is_sphere = false;
    Sphere sphere;
    int area_light = -1;  // index into Scene::lights for emissive surfaces
    int caster = -1;      // caster index, or -1 (set by finalize)
    bool catcher = false; // set by finalize
    // False: camera rays pass through the surface (it still lights, reflects and shadows), as
    // Blender's lights are invisible to the camera.
    bool visible_to_camera = true;
    // Motion within the shutter (core/math/motion.h): surfaces and media alike.
    Motion motion;
    // Hidden on this frame (`visible`: false): no geometry, medium or light; a caster's layers
    // stay in the layout, black.
    bool hidden = false;
};

struct Scene {
    std::string path;  // the scene file, for messages
    int frame = 1;     // the frame this scene was built for (seeds the sampler, picks assets)
    FrameRange frames; // the scene file's `render.frames`
    RenderSettings settings;
    Camera camera;
    std::vector<Material> materials;
    std::vector<std::vector<TextureBinding>> material_textures; // per material; empty: none
    std::vector<SceneTexture> textures;
    std::vector<SceneObject> objects;
    // One entry per placed medium: an instanced medium has one per instance, all sharing it,
    // and objects using the same VDB with the same settings share one too.
    std::vector<std::shared_ptr<Medium>> media;
    std::vector<int> medium_object; // media index -> object index
    // Per entry: the map from the shared medium as built to its object's placement, then the
    // instance's (world from object). Identity for a medium of its own.
    std::vector<Mat4> medium_share, medium_instance;
    std::vector<Light> lights;
    int environment = -1;       // index into lights, or -1 (black)
    LightSampler light_sampler; // which light a point samples (set by finalize)
    // Declared before the accel, which holds pointers to them: destroyed after it.
    std::vector<std::unique_ptr<SurfaceCoverage>> coverages; // cut-out surfaces
    std::unique_ptr<Accel> accel;
    std::unique_ptr<MediumSet> medium_set;
    ShadowLayerSettings shadow_layers;
    LayerLayout layer_layout;         // from shadow_layers (set by finalize)
    std::vector<int> medium_caster;   // media index -> caster index or -1 (set by finalize)
    std::vector<char> medium_catcher; // media index -> is a catcher (set by finalize)
    // Rebuilds the layer layout (after a bootstrap pass disabled layers, say).
    void update_layer_layout();
    // Names of the layer splits ("" without splits; else e.g. "key_direct"), by split index.
    std::vector<std::string> split_names;
    // Split index of light reaching a path through light `light` (-1: unknown) after `depth`
    // scattering events (<= 1: direct).
    int split_of(int light, int depth) const {
        const int n = shadow_layers.split_by_light ? std::max(1, int(lights.size())) : 1;
        const int l = shadow_layers.split_by_light ? std::max(0, std::min(light, n - 1)) : 0;
        return shadow_layers.split_direct_indirect ? 2 * l + (depth > 1 ? 1 : 0) : l;
    }

    int find_object(const std::string& name) const;
    // Medium entry m's motion for the medium set: its placement (medium_share, medium_instance)
    // composed with its object's motion.
    Motion medium_motion(size_t m) const;
    // Builds the Embree scene, area-light tables and the medium set. Called once after loading.
    void finalize();
};

} // namespace umbra
