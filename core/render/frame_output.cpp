#include "core/render/frame_output.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>

#include "core/io/exr_writer.h"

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
        const int sp = layout.split(i);
        if (sp < int(scene.split_names.size()) && !scene.split_names[sp].empty()) {
            name += "__"; // a double underscore sets the split apart from caster names
            name += sanitize(scene.split_names[sp]);
        }
        std::string unique = name;
        for (int k = 2; used.count(unique); ++k) unique = name + "_" + std::to_string(k);
        used.insert(unique);
        out.push_back(unique);
    }
    return out;
}

std::vector<std::string> scattered_part_names(const Scene& scene) {
    std::vector<std::string> out;
    for (int c : scene.shadow_layers.casters)
        out.push_back("scattered_" + sanitize(scene.objects[c].name));
    return out;
}

std::vector<std::string> frame_channel_names(const Scene& scene) {
    std::vector<std::string> names = {"R", "G", "B", "A"};
    for (const std::string& part : layer_part_names(scene))
        for (const char* c : {".R", ".G", ".B"}) names.push_back(part + c);
    const LayerLayout& layout = scene.layer_layout;
    if (layout.aovs().scattered) {
        std::vector<std::string> parts = scattered_part_names(scene);
        parts.push_back("scattered");
        for (const std::string& part : parts)
            for (const char* c : {".R", ".G", ".B"}) names.push_back(part + c);
    }
    if (layout.aovs().zero_radiance) names.push_back("zero_radiance.Y");
    return names;
}

namespace {

double mean_rgb(const Image& img, int ch) {
    double s = 0;
    const size_t n = size_t(img.width) * img.height;
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) s += img.data[i * img.channels() + ch + c];
    return n ? s / double(3 * n) : 0.0;
}

// A part made of channels of the dense base image (main, AOVs).
ExrPartSource base_part(const std::string& name, const Image& base,
                        std::vector<std::pair<std::string, int>> channels,
                        const std::map<std::string, std::string>& attrs) {
    ExrPartSource p;
    p.name = name;
    p.attributes = attrs;
    std::vector<int> source;
    for (const auto& [n, c] : channels) p.channels.push_back(n), source.push_back(c);
    const Image* img = &base;
    p.fill = [img, source](int y0, int y1, float* out) -> std::optional<float> {
        const size_t nc = size_t(img->channels());
        for (size_t px = size_t(y0) * img->width; px < size_t(y1) * img->width; ++px)
            for (int c : source) *out++ = img->data[px * nc + size_t(c)];
        return std::nullopt;
    };
    return p;
}

std::string mean_text(double m) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", m);
    return buf;
}

// The shadow ratio I / (I + S) of one channel: 1 where nothing is lost.
float shadow_ratio(double I, double S) {
    return I + S > 0 ? float(I / (I + S)) : 1.0f;
}

std::vector<std::string> rgb_names(const std::string& part) {
    return {part + ".R", part + ".G", part + ".B"};
}

} // namespace

std::vector<int> surviving_layers(const Scene& scene, const ResolvedFrame& frame) {
    const LayerLayout& layout = scene.layer_layout;
    const float threshold = scene.shadow_layers.prune_threshold;
    const double main_energy = mean_rgb(frame.base, 0);
    std::vector<int> keep;
    for (int i = 1; i <= layout.num_layers(); ++i)
        if (threshold <= 0 || frame.layer_mean(i) >= threshold * main_energy) keep.push_back(i);
    return keep;
}

void write_frame_exr(const std::string& path, const Scene& scene, const Image& image,
                     const FrameMetadata& meta) {
    write_frame_exr(path, scene, ResolvedFrame::from_dense(image, scene.layer_layout.num_layers()),
                    meta);
}

ExrWriteStats write_frame_exr(const std::string& path, const Scene& scene,
                              const ResolvedFrame& frame, const FrameMetadata& meta) {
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
    // Samples dropped as NaN/inf (each left its pixel's mean; docs/estimator.md §6).
    common["umbra/invalid_samples"] = std::to_string(meta.stats.invalid_samples);
    std::string casters;
    for (int c : scene.shadow_layers.casters)
        casters += (casters.empty() ? "" : ",") + scene.objects[c].name;
    common["umbra/scene_casters"] = casters;
    common["umbra/max_order"] = std::to_string(scene.shadow_layers.max_order);

    const LayerLayout& layout = scene.layer_layout;
    if (frame.num_layers != layout.num_layers())
        throw std::runtime_error(path + ": the frame's layers do not match the scene's");
    const std::vector<int> keep = surviving_layers(scene, frame);
    // Pruned layers: those a bootstrap pass disabled and those found negligible now.
    std::string pruned;
    auto note_pruned = [&](uint32_t mask) {
        if (!pruned.empty()) pruned += ';'; // appended apart: GCC 12 -Wrestrict false positive
        pruned += layer_caster_list(scene, mask);
    };
    for (uint32_t m : scene.shadow_layers.disabled_layers) note_pruned(m);
    for (int i = 1, k = 0; i <= layout.num_layers(); ++i) {
        if (k < int(keep.size()) && keep[k] == i) {
            ++k;
            continue;
        }
        note_pruned(layout.mask(i));
    }
    common["umbra/pruned_layers"] = pruned;
    snprintf(buf, sizeof buf, "%g", scene.shadow_layers.prune_threshold);
    common["umbra/prune_threshold"] = buf;
    std::string catchers;
    for (int c : scene.shadow_layers.catchers)
        catchers += (catchers.empty() ? "" : ",") + scene.objects[c].name;
    common["umbra/catchers"] = catchers;

    const Image& base = frame.base;
    std::vector<ExrPartSource> parts;
    parts.push_back(base_part("rgba", base, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, common));
    parts.back().attributes["umbra/casters"] = "";
    parts.back().attributes["umbra/mean"] = mean_text(mean_rgb(base, 0));
    const std::vector<std::string> names = layer_part_names(scene);
    const ResolvedFrame* f = &frame;
    for (int i : keep) {
        ExrPartSource p;
        p.name = names[i - 1];
        p.channels = rgb_names(p.name);
        p.attributes = common;
        p.attributes["umbra/casters"] = layer_caster_list(scene, layout.mask(i));
        if (layout.splits() > 1) p.attributes["umbra/split"] = scene.split_names[layout.split(i)];
        p.attributes["umbra/mean"] = mean_text(frame.layer_mean(i));
        p.fill = [f, i](int y0, int y1, float* out) -> std::optional<float> {
            if (!f->layer_rows(i, y0, y1, out)) return 0.0f;
            return std::nullopt;
        };
        parts.push_back(std::move(p));
    }
    // Shadow ratio I / (I + S) per layer (paper Fig. 9): 1 where nothing is lost, so 1 over
    // every chunk where the layer is empty.
    if (layout.aovs().shadow_ratio)
        for (int i : keep) {
            ExrPartSource p;
            p.name = "ratio" + names[i - 1].substr(6); // shadow_x -> ratio_x
            p.channels = rgb_names(p.name);
            p.attributes = common;
            p.attributes["umbra/casters"] = layer_caster_list(scene, layout.mask(i));
            p.attributes["umbra/aov"] = "shadow_ratio";
            {
                // 1 wherever the layer is empty; the layer's pixels otherwise.
                const size_t n = size_t(frame.width) * frame.height;
                double sum = 3.0 * double(n - frame.layer_entries(i));
                const size_t nb = size_t(base.channels());
                for (uint64_t e = frame.layer_begin[i - 1]; e < frame.layer_begin[i]; ++e)
                    for (int c = 0; c < 3; ++c) {
                        const double I = base.data[size_t(frame.pixel[e]) * nb + size_t(c)];
                        const double S = frame.rgb[e * 3 + size_t(c)];
                        sum += shadow_ratio(I, S);
                    }
                p.attributes["umbra/mean"] = mean_text(n ? sum / double(3 * n) : 0.0);
            }
            auto layer = std::make_shared<std::vector<float>>();
            p.fill = [f, i, layer](int y0, int y1, float* out) -> std::optional<float> {
                const size_t n = size_t(y1 - y0) * f->width;
                layer->resize(n * 3);
                if (!f->layer_rows(i, y0, y1, layer->data())) return 1.0f;
                const Image& b = f->base;
                const size_t nb = size_t(b.channels());
                for (size_t k = 0; k < n; ++k)
                    for (int c = 0; c < 3; ++c) {
                        const double I = b.data[(size_t(y0) * f->width + k) * nb + size_t(c)];
                        const double S = (*layer)[k * 3 + size_t(c)];
                        out[k * 3 + size_t(c)] = shadow_ratio(I, S);
                    }
                return std::nullopt;
            };
            parts.push_back(std::move(p));
        }
    if (layout.aovs().scattered) {
        const std::vector<std::string> sn = scattered_part_names(scene);
        auto rgb_of = [&](const std::string& name, int frame_channel) {
            const int c = frame.base_channel(frame_channel);
            ExrPartSource p = base_part(
                name, base, {{name + ".R", c}, {name + ".G", c + 1}, {name + ".B", c + 2}}, common);
            p.attributes["umbra/mean"] = mean_text(mean_rgb(base, c));
            return p;
        };
        for (size_t c = 0; c < sn.size(); ++c) {
            parts.push_back(rgb_of(sn[c], layout.scattered_channel(int(c))));
            parts.back().attributes["umbra/casters"] = layer_caster_list(scene, 1u << c);
            parts.back().attributes["umbra/aov"] = "scattered";
        }
        parts.push_back(rgb_of("scattered", layout.scattered_all_channel()));
        parts.back().attributes["umbra/casters"] = layer_caster_list(scene, (1u << sn.size()) - 1);
        parts.back().attributes["umbra/aov"] = "scattered_all";
    }
    if (layout.aovs().zero_radiance) {
        parts.push_back(base_part(
            "zero_radiance", base,
            {{"zero_radiance.Y", frame.base_channel(layout.zero_radiance_channel())}}, common));
        parts.back().attributes["umbra/casters"] = "";
        parts.back().attributes["umbra/aov"] = "zero_radiance";
        const int zc = frame.base_channel(layout.zero_radiance_channel());
        double z = 0;
        for (size_t px = 0; px < size_t(base.width) * base.height; ++px)
            z += base.data[px * size_t(base.channels()) + size_t(zc)];
        parts.back().attributes["umbra/mean"] =
            mean_text(z / double(size_t(base.width) * size_t(base.height)));
    }
    return write_exr_parts(path, frame.width, frame.height, parts);
}

} // namespace umbra
