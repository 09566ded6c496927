#include "coordinator/rpc_metrics.h"

#include <ctime>

namespace umbra::coord {

uint64_t thread_cpu_micros() {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return uint64_t(ts.tv_sec) * 1000000u + uint64_t(ts.tv_nsec) / 1000u;
}

const char* rpc_name(Rpc rpc) {
    switch (rpc) {
    case Rpc::kRegister:
        return "register";
    case Rpc::kLease:
        return "lease";
    case Rpc::kHeartbeat:
        return "heartbeat";
    case Rpc::kComplete:
        return "complete";
    case Rpc::kFail:
        return "fail";
    case Rpc::kSubmit:
        return "submit";
    case Rpc::kGetJob:
        return "get_job";
    case Rpc::kListJobs:
        return "list_jobs";
    case Rpc::kWatchJob:
        return "watch_job";
    case Rpc::kCancelJob:
        return "cancel_job";
    case Rpc::kFetchOutput:
        return "fetch_output";
    case Rpc::kHasBlobs:
        return "has_blobs";
    case Rpc::kUploadBlob:
        return "upload_blob";
    case Rpc::kFetchBlob:
        return "fetch_blob";
    case Rpc::kCount:
        break;
    }
    return "?";
}

bool rpc_is_per_task(Rpc rpc) {
    return rpc == Rpc::kLease || rpc == Rpc::kHeartbeat || rpc == Rpc::kComplete ||
           rpc == Rpc::kFail;
}

} // namespace umbra::coord
