#pragma once
// Local mode: a job run in one process without network, through the same spec, task list,
// per-task renderer and merge as the farm (so a local frame is bit-identical to a farm frame).
#include <functional>
#include <string>

#include "core/film/frame_buffer.h"
#include "core/film/resolved_frame.h"
#include "core/job/job_spec.h"

namespace umbra {

struct LocalJobHooks {
    std::function<void(const Scene&)> on_frame_start;
    std::function<void(size_t done, size_t total)> on_progress; // tasks of the current frame
    std::function<void(const Scene&, const std::string& path, const ResolvedFrame&,
                       const RenderStats&, double seconds)>
        on_frame_done;
};

// Renders frames spec.first_frame..spec.last_frame (the spec must be resolved) with `threads`
// threads (0: all cores) over the frame's tasks.
// `first`, when given, is the first frame already loaded by load_job_frame() without its
// bootstrap pass (the caller validated the scene with it), so it is not loaded twice.
void run_local_job(const std::string& scene_path, const JobSpec& spec, int threads,
                   const LocalJobHooks& hooks = {}, std::unique_ptr<Scene> first = nullptr);

} // namespace umbra
