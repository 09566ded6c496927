#pragma once
// A rendered frame -> its multi-part EXR (docs/exr-layout.md): part `rgba` first, then one part per
// shadow layer, every part tagged with the caster set it measures. Shared by `umbra render` and the
// farm.
#include <map>
#include <string>
#include <vector>

#include "core/film/frame_buffer.h"
#include "core/film/resolved_frame.h"
#include "core/io/exr_writer.h"
#include "core/scene/scene.h"

namespace umbra {

// Names of the image channels of a frame: R, G, B, A, then <part>.R/G/B per shadow layer.
std::vector<std::string> frame_channel_names(const Scene& scene);
// Part name of layer `index` (1-based): "shadow_" + the casters' names, made safe for
// compositors (letters, digits, underscore) and unique.
std::vector<std::string> layer_part_names(const Scene& scene);
// Per-caster scattered AOV part names: "scattered_" + the caster's name.
std::vector<std::string> scattered_part_names(const Scene& scene);
// Layer indices (1-based) that are written: all, or those above the pruning threshold.
std::vector<int> surviving_layers(const Scene& scene, const ResolvedFrame& frame);
// Caster names of a layer, sorted, comma-separated: the `umbra/casters` attribute.
std::string layer_caster_list(const Scene& scene, uint32_t mask);

struct FrameMetadata {
    double render_seconds = 0;
    RenderStats stats;
    std::map<std::string, std::string> extra; // added to every part
};

// Writes part by part from the sparse form: the frame is never made dense, and a layer's
// empty chunks cost a copy of one compressed block (core/io/exr_writer.h).
ExrWriteStats write_frame_exr(const std::string& path, const Scene& scene,
                              const ResolvedFrame& frame, const FrameMetadata& meta);
// The same from a dense frame image (its channels as frame_channel_names(): tests).
void write_frame_exr(const std::string& path, const Scene& scene, const Image& image,
                     const FrameMetadata& meta);

} // namespace umbra
