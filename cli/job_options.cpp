#include "cli/job_options.h"

#include <CLI/CLI.hpp>

#include "core/scene/scene_loader.h"

namespace umbra::cli {

void add_job_options(CLI::App* cmd, JobOptions& o, int tile) {
    o.tile = tile;
    cmd->add_option("--frames", o.frames,
                    "Frames: F or A-B (default: the scene's render.frames, else 1)");
    cmd->add_option("--frame-step", o.frame_step,
                    "Every Nth frame of the range (default: the scene's render.frame_step)");
    cmd->add_option("--resolution", o.resolution, "Resolution WxH (overrides the scene)");
    cmd->add_option("--spp", o.spp, "Samples per pixel (overrides the scene)");
    cmd->add_option("--seed", o.seed, "Sampler seed (overrides the scene)");
    cmd->add_option("--tile", o.tile, "Tile size in pixels");
    cmd->add_option("--sample-splits", o.sample_splits,
                    "Tasks per tile, by sample range (merged by weighted sum)");
    cmd->add_option(
           "--casters", o.casters,
           "Comma-separated shadow casters, replacing the scene's (\"\" = none: a standard render)")
        ->each([&o](const std::string&) { o.casters_given = true; });
    cmd->add_option("--remove", o.remove, "Delete this object (repeatable)")->take_all();
    cmd->add_option("--black", o.black, "Make this object purely absorbing (repeatable)")
        ->take_all();
}

bool job_spec_from_options(const JobOptions& o, JobSpec* spec, std::string* error) {
    spec->spp = o.spp;
    spec->seed = o.seed;
    spec->tile = o.tile;
    spec->sample_splits = o.sample_splits;
    spec->frame_step = o.frame_step;
    if (o.casters_given) spec->override_casters = true, spec->casters = split_names(o.casters);
    spec->remove = o.remove;
    spec->black = o.black;
    if (!o.resolution.empty() && !parse_resolution(o.resolution, &spec->width, &spec->height)) {
        *error = "--resolution '" + o.resolution + "': expected WxH, e.g. 256x256";
        return false;
    }
    if (!o.frames.empty()) {
        std::string err;
        if (!parse_frame_spec(o.frames, &spec->first_frame, &spec->last_frame, &err)) {
            *error = "--frames " + err;
            return false;
        }
    }
    return true;
}

} // namespace umbra::cli
