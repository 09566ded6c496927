#include "coordinator/job_paths.h"

#include <filesystem>

#include "coordinator/coordinator.h"

namespace umbra::coord {

JobAssets job_assets(Coordinator& c, const Lease& job) {
    JobAssets a;
    if (!job.shared_root.empty()) {
        a.shared = true;
        a.scene_path = (std::filesystem::path(job.shared_root) / job.scene).string();
        return a;
    }
    for (const v1::Asset& asset : job.assets) a.map[asset.name()] = c.blob_path(asset.sha256());
    a.scene_path = a.map.count(job.scene) ? a.map[job.scene] : std::string();
    return a;
}

} // namespace umbra::coord
