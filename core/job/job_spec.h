#pragma once
// What a user asks of a render, locally or on the farm: which scene, which frames, the overrides
// of the scene's settings, how the frames are cut into tasks and where the EXRs go. The same
// spec drives `umbra render` and a farm job, so both build exactly the same tasks.
#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/film/tile.h"
#include "core/scene/scene_loader.h"

namespace umbra {

struct JobSpec {
    static constexpr int kSceneFrames = INT32_MIN; // first/last: take the scene's range
    int first_frame = kSceneFrames, last_frame = kSceneFrames;
    int frame_step = 0; // every frame_step-th frame from first_frame; 0: the scene's (1 without)
    // The frames a resolved spec renders: first_frame, first_frame + frame_step, ... <= last.
    std::vector<int> frames() const;
    long long frame_count() const {
        return last_frame < first_frame
                   ? 0
                   : (static_cast<long long>(last_frame) - first_frame) / std::max(1, frame_step) + 1;
    }
    int width = 0, height = 0; // 0: the scene's resolution
    int spp = 0;               // 0: the scene's
    long long seed = -1;       // < 0: the scene's
    int tile = 64;             // tile edge in pixels
    int sample_splits = 1;     // tasks per tile, each a contiguous range of the samples
    bool override_casters = false;
    std::vector<std::string> casters;
    std::vector<std::string> remove, black; // SceneEdits: reference renders of docs/estimator.md §8
    int priority = 0;                       // higher first
    std::string output; // EXR path pattern, `#` runs replaced by the frame number
};

// "7" or "1-24" -> first, last. Returns false with `error` set otherwise.
bool parse_frame_spec(const std::string& text, int* first, int* last, std::string* error);
// "256x256" -> width, height (each 1..16384). Returns false otherwise.
bool parse_resolution(const std::string& text, int* width, int* height);
// Resolves kSceneFrames against the scene's range and checks the spec's fields; throws
// SceneError (for a frame outside the scene's range) or std::invalid_argument with a message
// naming the field.
void resolve_job_spec(JobSpec& spec, const FrameRange& scene_range);
// The output path of `frame`; a pattern without `#` is only valid for one frame.
std::string frame_output_path(const std::string& pattern, int frame);

// Loads frame `frame` of the scene with the spec's overrides applied and, when the scene asks
// for it, runs the bootstrap pass (`threads` threads) that disables negligible layers. Every
// worker and the local renderer build a frame through this one function.
std::unique_ptr<Scene> load_job_frame(const std::string& scene_path, const JobSpec& spec, int frame,
                                      const std::map<std::string, std::string>* assets, int threads,
                                      bool run_bootstrap = true,
                                      const std::string& display_name = "",
                                      const std::function<void(const std::string&)>& on_asset = {},
                                      bool layout_only = false);

// What decides a frame's tasks: the pixels rendered (the crop window) and the samples per pixel.
struct FrameWindow {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    int spp = 0;
};
FrameWindow frame_window(const Scene& scene);

// A frame's tile tasks in their canonical order (tiles row-major, then sample ranges): results
// are always merged in this order, which is what makes a frame bit-identical however its tasks
// were scheduled.
std::vector<TileTask> job_frame_tasks(const Scene& scene, const JobSpec& spec);
std::vector<TileTask> job_frame_tasks(int frame, const FrameWindow& window, const JobSpec& spec);

} // namespace umbra
