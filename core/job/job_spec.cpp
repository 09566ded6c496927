#include "core/job/job_spec.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "core/render/bootstrap.h"
#include "core/scene/sequence.h"

namespace umbra {

bool parse_frame_spec(const std::string& text, int* first, int* last, std::string* error) {
    int a = 0, b = 0, n = 0;
    if (std::sscanf(text.c_str(), "%d-%d%n", &a, &b, &n) == 2 && size_t(n) == text.size()) {
    } else if (std::sscanf(text.c_str(), "%d%n", &a, &n) == 1 && size_t(n) == text.size()) {
        b = a;
    } else {
        *error = "'" + text + "': expected a frame (7) or a range (1-24)";
        return false;
    }
    if (b < a) {
        *error = "'" + text + "': the last frame is before the first";
        return false;
    }
    if (b - a >= 1000000) {
        *error = "'" + text + "': more than a million frames";
        return false;
    }
    *first = a, *last = b;
    return true;
}

bool parse_resolution(const std::string& s, int* w, int* h) {
    int a = 0, b = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X'))
        return false;
    if (a < 1 || b < 1 || a > 16384 || b > 16384) return false;
    *w = a, *h = b;
    return true;
}

std::vector<int> JobSpec::frames() const {
    std::vector<int> out;
    for (long long f = first_frame; f <= last_frame; f += std::max(1, frame_step))
        out.push_back(int(f));
    return out;
}

void resolve_job_spec(JobSpec& spec, const FrameRange& range) {
    if (spec.frame_step == 0) spec.frame_step = range.step;
    if (spec.frame_step < 1 || spec.frame_step > 1000000)
        throw std::invalid_argument("frame_step: must be 1..1000000");
    if (spec.first_frame == JobSpec::kSceneFrames) spec.first_frame = range.first;
    if (spec.last_frame == JobSpec::kSceneFrames)
        spec.last_frame = range.declared ? range.last : spec.first_frame;
    if (spec.last_frame < spec.first_frame)
        throw std::invalid_argument("frames: the last frame is before the first");
    if (range.declared && (spec.first_frame < range.first || spec.last_frame > range.last))
        throw SceneError("frames " + std::to_string(spec.first_frame) + "-" +
                         std::to_string(spec.last_frame) + " are outside the scene's range " +
                         std::to_string(range.first) + "-" + std::to_string(range.last) +
                         " (render.frames)");
    if (spec.tile < 1 || spec.tile > 16384) throw std::invalid_argument("tile: must be 1..16384");
    if (spec.sample_splits < 1 || spec.sample_splits > 4096)
        throw std::invalid_argument("sample_splits: must be 1..4096");
    if (spec.spp < 0 || spec.spp > (1 << 20)) throw std::invalid_argument("spp: must be 1..2^20");
    if (spec.width < 0 || spec.height < 0 || spec.width > 16384 || spec.height > 16384 ||
        (spec.width == 0) != (spec.height == 0))
        throw std::invalid_argument("resolution: expected WxH with 1 <= W, H <= 16384");
    if (spec.output.empty()) throw std::invalid_argument("output: no output path given");
    if (spec.frame_count() > 1 && !has_frame_pattern(spec.output))
        throw std::invalid_argument(
            "output: '" + spec.output + "' has no #### for the frame number, but the job renders " +
            std::to_string(spec.frame_count()) + " frames");
}

std::string frame_output_path(const std::string& pattern, int frame) {
    return expand_frame_pattern(pattern, frame);
}

std::unique_ptr<Scene> load_job_frame(const std::string& scene_path, const JobSpec& spec, int frame,
                                      const std::map<std::string, std::string>* assets, int threads,
                                      bool run_bootstrap, const std::string& display_name,
                                      const std::function<void(const std::string&)>& on_asset,
                                      bool layout_only) {
    SceneEdits edits;
    edits.override_casters = spec.override_casters;
    edits.casters = spec.casters;
    edits.remove = spec.remove;
    edits.black = spec.black;
    LoadOptions lo;
    lo.frame = frame;
    lo.assets = assets;
    lo.display_name = display_name;
    lo.on_asset = on_asset;
    lo.layout_only = layout_only;
    std::unique_ptr<Scene> scene = load_scene(scene_path, edits, lo);
    if (spec.spp > 0) scene->settings.spp = spec.spp;
    if (spec.width > 0) scene->camera.set_resolution(spec.width, spec.height);
    if (spec.seed >= 0) scene->settings.seed = uint64_t(spec.seed);
    if (run_bootstrap) bootstrap_prune_layers(*scene, threads);
    return scene;
}

FrameWindow frame_window(const Scene& scene) {
    const Camera& c = scene.camera;
    return {c.crop_x0, c.crop_y0, c.crop_x1, c.crop_y1, scene.settings.spp};
}

std::vector<TileTask> job_frame_tasks(const Scene& scene, const JobSpec& spec) {
    return job_frame_tasks(scene.frame, frame_window(scene), spec);
}

std::vector<TileTask> job_frame_tasks(int frame, const FrameWindow& w, const JobSpec& spec) {
    const std::vector<TileTask> tiles =
        make_tile_tasks(frame, w.x0, w.y0, w.x1, w.y1, spec.tile, w.spp);
    const int spp = w.spp;
    const int splits = std::min(spec.sample_splits, spp);
    std::vector<TileTask> tasks;
    tasks.reserve(tiles.size() * size_t(splits));
    for (const TileTask& t : tiles)
        for (int k = 0; k < splits; ++k) {
            TileTask s = t;
            s.sample_begin = int(int64_t(spp) * k / splits);
            s.sample_end = int(int64_t(spp) * (k + 1) / splits);
            tasks.push_back(s);
        }
    return tasks;
}

} // namespace umbra
