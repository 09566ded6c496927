#pragma once
// The wire's JobSpec <-> core's JobSpec: one place that knows both.
#include "core/job/job_spec.h"
#include "umbra/v1/common.pb.h"

namespace umbra::wire {

JobSpec from_proto(const v1::JobSpec& p);
v1::JobSpec to_proto(const JobSpec& s);
TileTask from_proto(const v1::TileTask& p);
void to_proto(const TileTask& t, v1::TileTask* p);
// "queued", "running", "done", "failed", "cancelled" ("unknown" otherwise): what the CLI, the
// dashboard and /metrics call a job state.
const char* job_state_name(v1::JobState s);

} // namespace umbra::wire
