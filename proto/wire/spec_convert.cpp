#include "proto/wire/spec_convert.h"

namespace umbra::wire {

JobSpec from_proto(const v1::JobSpec& p) {
    JobSpec s;
    if (!p.frames_from_scene()) s.first_frame = p.first_frame(), s.last_frame = p.last_frame();
    s.frame_step = p.frame_step();
    s.width = p.width(), s.height = p.height();
    s.spp = p.spp();
    s.seed = p.seed();
    s.tile = p.tile() > 0 ? p.tile() : 64;
    s.sample_splits = p.sample_splits() > 0 ? p.sample_splits() : 1;
    s.override_casters = p.override_casters();
    s.casters.assign(p.casters().begin(), p.casters().end());
    s.remove.assign(p.remove().begin(), p.remove().end());
    s.black.assign(p.black().begin(), p.black().end());
    s.priority = p.priority();
    s.output = p.output();
    return s;
}

v1::JobSpec to_proto(const JobSpec& s) {
    v1::JobSpec p;
    if (s.first_frame == JobSpec::kSceneFrames) {
        p.set_frames_from_scene(true);
    } else {
        p.set_first_frame(s.first_frame);
        p.set_last_frame(s.last_frame);
    }
    p.set_frame_step(s.frame_step);
    p.set_width(s.width), p.set_height(s.height);
    p.set_spp(s.spp);
    p.set_seed(s.seed);
    p.set_tile(s.tile);
    p.set_sample_splits(s.sample_splits);
    p.set_override_casters(s.override_casters);
    for (const auto& c : s.casters) p.add_casters(c);
    for (const auto& c : s.remove) p.add_remove(c);
    for (const auto& c : s.black) p.add_black(c);
    p.set_priority(s.priority);
    p.set_output(s.output);
    return p;
}

TileTask from_proto(const v1::TileTask& p) {
    return {p.frame(), p.x0(), p.y0(), p.x1(), p.y1(), p.sample_begin(), p.sample_end()};
}

void to_proto(const TileTask& t, v1::TileTask* p) {
    p->set_frame(t.frame), p->set_x0(t.x0), p->set_y0(t.y0), p->set_x1(t.x1), p->set_y1(t.y1);
    p->set_sample_begin(t.sample_begin), p->set_sample_end(t.sample_end);
}

const char* job_state_name(v1::JobState s) {
    switch (s) {
    case v1::JOB_QUEUED:
        return "queued";
    case v1::JOB_RUNNING:
        return "running";
    case v1::JOB_DONE:
        return "done";
    case v1::JOB_FAILED:
        return "failed";
    case v1::JOB_CANCELLED:
        return "cancelled";
    default:
        return "unknown";
    }
}

} // namespace umbra::wire
