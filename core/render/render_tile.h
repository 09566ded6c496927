#pragma once
#include "core/film/tile.h"
#include "core/scene/scene.h"

namespace umbra {

// Renders one tile task: every pixel's samples in index order, so the sums depend on the task's
// pixels and sample range only. Single-threaded; callers parallelise over tiles.
TileResult render_tile(const Scene& scene, const TileTask& task);

} // namespace umbra
