#include "core/io/frame_output.h"

#include <algorithm>
#include <cstdio>
#include <set>

#include "core/io/exr_io.h"

namespace umbra {

static std::string sanitize(const std::string& s) {
    std::string r;
    for (char c : s) r += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
    return r.empty() ? "x" : r;
}

std::string layer_caster_list(const Scene& scene, uint32_t mask) {
    std::vector<std::string> names;
    for (size_t c = 0; c < scene.shadow_layers.casters.size(); ++c)
        if (mask >> c & 1) names.push_back(scene.objects[scene.shadow_layers.casters[c]].name);
    std::sort(names.begin(), names.end());
    std::string r;
    for (const auto& n : names) r += (r.empty() ? "" : ",") + n;
    return r;
}

std::vector<std::string> layer_part_names(const Scene& scene) {
    const LayerLayout& layout = scene.layer_layout;
    std::vector<std::string> out;
    std::set<std::string> used = {"rgba"};
    for (int i = 1; i <= layout.num_layers(); ++i) {
        std::string name = "shadow";
        for (size_t c = 0; c < scene.shadow_layers.casters.size(); ++c)
            if (layout.mask(i) >> c & 1) {
                name += '_'; // appended separately: GCC 12 -Wrestrict false positive on "_" + s
                name += sanitize(scene.objects[scene.shadow_layers.casters[c]].name);
            }
        std::string unique = name;
        for (int k = 2; used.count(unique); ++k) unique = name + "_" + std::to_string(k);
        used.insert(unique);
        out.push_back(unique);
    }
    return out;
}

std::vector<std::string> frame_channel_names(const Scene& scene) {
    std::vector<std::string> names = {"R", "G", "B", "A"};
    for (const std::string& part : layer_part_names(scene))
        for (const char* c : {".R", ".G", ".B"}) names.push_back(part + c);
    return names;
}

void write_frame_exr(const std::string& path, const Scene& scene, const Image& image,
                     const FrameMetadata& meta) {
    std::map<std::string, std::string> common = meta.extra;
    char buf[64];
    common["umbra/spp"] = std::to_string(scene.settings.spp);
    common["umbra/seed"] = std::to_string(scene.settings.seed);
    common["umbra/max_depth"] = std::to_string(scene.settings.max_depth);
    snprintf(buf, sizeof buf, "%.3f", meta.render_seconds);
    common["umbra/render_time_seconds"] = buf;
    const double zrp = meta.stats.samples ? 100.0 * double(meta.stats.zero_radiance_paths) /
                                                double(meta.stats.samples)
                                          : 0.0;
    snprintf(buf, sizeof buf, "%.2f", zrp);
    common["umbra/zero_radiance_paths_percent"] = buf;
    std::string casters;
    for (int c : scene.shadow_layers.casters)
        casters += (casters.empty() ? "" : ",") + scene.objects[c].name;
    common["umbra/scene_casters"] = casters;
    common["umbra/max_order"] = std::to_string(scene.shadow_layers.max_order);

    std::vector<ExrPart> parts;
    ExrPart main{"rgba", &image, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, common};
    main.attributes["umbra/casters"] = "";
    parts.push_back(main);
    const std::vector<std::string> names = layer_part_names(scene);
    for (size_t i = 0; i < names.size(); ++i) {
        const int ch = LayerLayout::channel(int(i) + 1);
        ExrPart p{names[i],
                  &image,
                  {{names[i] + ".R", ch}, {names[i] + ".G", ch + 1}, {names[i] + ".B", ch + 2}},
                  common};
        p.attributes["umbra/casters"] =
            layer_caster_list(scene, scene.layer_layout.mask(int(i) + 1));
        parts.push_back(std::move(p));
    }
    write_exr(path, parts);
}

} // namespace umbra
