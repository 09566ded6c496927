#pragma once
// The options `umbra render` and `umbra submit` share: which frames, what overrides the scene,
// how frames are cut into tasks, and the reference-render edits (docs/cli.md). One set, so both
// commands take the same flags and build a JobSpec the same way; every range is checked once,
// by resolve_job_spec (core/job/job_spec.h).
#include <string>
#include <vector>

#include "core/job/job_spec.h"

namespace CLI {
class App;
}

namespace umbra::cli {

struct JobOptions {
    std::string frames;     // F or A-B
    int frame_step = 0;     // 0: the scene's
    std::string resolution; // WxH
    int spp = 0;
    long long seed = -1;
    int tile = 64;
    int sample_splits = 1;
    bool casters_given = false;
    std::string casters; // comma-separated; "" with casters_given: none
    std::vector<std::string> remove, black;
};

// Adds the shared flags to `cmd`; `tile` is the command's default tile size.
void add_job_options(CLI::App* cmd, JobOptions& o, int tile);
// The JobSpec the options ask for (output not set); false with `error` ("--frames ...") if a
// flag's text cannot be read. Ranges are left to resolve_job_spec.
bool job_spec_from_options(const JobOptions& o, JobSpec* spec, std::string* error);

} // namespace umbra::cli
