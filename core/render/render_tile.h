#pragma once
#include <atomic>
#include <functional>
#include <stdexcept>

#include "core/film/tile.h"
#include "core/scene/scene.h"

namespace umbra {

// Renders one tile task: every pixel's samples in index order, so the sums depend on the task's
// pixels and sample range only. Single-threaded; callers parallelise over tiles.
TileResult render_tile(const Scene& scene, const TileTask& task);

struct RenderCancelled : std::runtime_error {
    RenderCancelled() : std::runtime_error("render cancelled") {}
};

// The same tile rendered by `threads` threads (0: all cores) in row bands and stitched: the
// result is bit-identical to render_tile(). This is how a farm worker puts all its cores on one
// task. When `cancelled` returns true (asked between rows), stops and throws RenderCancelled.
TileResult render_tile_parallel(const Scene& scene, const TileTask& task, int threads,
                                const std::function<bool()>& cancelled = {});

} // namespace umbra
