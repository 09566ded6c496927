#pragma once
#include <functional>

#include "core/film/frame_buffer.h"
#include "core/scene/scene.h"

namespace umbra {

struct FrameOptions {
    int threads = 0; // 0: all cores
    int tile_size = 32;
    // Called after each finished tile with (tiles done, tiles total); serialised.
    std::function<void(size_t, size_t)> on_progress;
};

// Renders the scene's crop window as tile tasks in parallel (oneTBB) and merges them. The result
// is bit-identical for any tile size and thread count.
FrameBuffer render_frame(const Scene& scene, const FrameOptions& options);


} // namespace umbra
