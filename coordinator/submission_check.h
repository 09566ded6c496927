#pragma once
// Validation of a submission's scene and assets, done in a child process (`umbra-validate`) so
// that the coordinator never parses what clients upload: a truncated OpenVDB file that makes
// the library allocate gigabytes, loop or crash costs the child, not the farm. The child runs
// under an address-space limit, a CPU-time limit and a wall-clock timeout with no inherited
// descriptors but its pipes, and answers with a short result message (docs/reliability.md).
#include <map>
#include <optional>
#include <string>

#include "core/job/job_spec.h"

namespace umbra::coord {

struct SubmissionCheck {
    std::string scene_path;   // the scene file (a blob path, or a path in a shared folder)
    std::string display_name; // how messages name the scene
    JobSpec spec;
    std::optional<std::map<std::string, std::string>> assets; // name -> blob path; none: shared
    std::string shared_root; // shared mode: every file must resolve inside this folder
};

struct SubmissionVerdict {
    bool ok = false;
    std::string error; // bounded; names the file and the problem
    JobSpec spec;      // the spec with the scene's frame range resolved
    FrameWindow window;
};

struct ValidationLimits {
    uint64_t max_memory_mb = 2048;
    double max_cpu_seconds = 60;
    double timeout_seconds = 60;
};

// The check itself (what the child runs): loads the first frame with every asset, checks that
// every frame's assets exist and, in shared mode, stay inside the shared folder. `on_asset` is
// told each asset before it is read. Never throws.
SubmissionVerdict check_submission(const SubmissionCheck& check,
                                   const std::function<void(const std::string&)>& on_asset = {});

// Runs `validator` (the umbra-validate program) on `check` under `limits` and returns its
// verdict; a child that dies, hits a limit or answers nonsense gives a verdict naming the asset
// it was reading. Thread-safe.
SubmissionVerdict check_submission_in_child(const std::string& validator,
                                            const SubmissionCheck& check,
                                            const ValidationLimits& limits);

// The request and the verdict as the wire's messages (proto/umbra/v1/validation.proto): the
// child's stdin and stdout. The job spec travels as everywhere else, a v1::JobSpec.
std::string submission_check_to_bytes(const SubmissionCheck& check);
SubmissionCheck submission_check_from_bytes(const std::string& bytes);
std::string verdict_to_bytes(const SubmissionVerdict& v);
SubmissionVerdict verdict_from_bytes(const std::string& bytes);

// The umbra-validate program's main: reads a request on stdin, applies the limits given as
// arguments to itself, writes the verdict on stdout.
int validate_main(int argc, char** argv);

} // namespace umbra::coord
