#include "coordinator/job_paths.h"

#include <filesystem>

namespace umbra::coord {

namespace fs = std::filesystem;

JobAssets job_assets(const BlobFolder& blobs, const Lease& job) {
    JobAssets a;
    if (!job.shared_root.empty()) {
        a.shared = true;
        a.scene_path = (std::filesystem::path(job.shared_root) / job.scene).string();
        return a;
    }
    for (const v1::Asset& asset : job.assets) a.map[asset.name()] = blobs.path(asset.sha256());
    a.scene_path = a.map.count(job.scene) ? a.map[job.scene] : std::string();
    return a;
}

bool is_inside(const std::string& root, const std::string& path) {
    std::error_code ec;
    const fs::path r = fs::weakly_canonical(root, ec);
    if (ec) return false;
    const fs::path p = fs::weakly_canonical(path, ec);
    if (ec) return false;
    auto ri = r.begin(), pi = p.begin();
    for (; ri != r.end(); ++ri, ++pi)
        if (pi == p.end() || *ri != *pi) {
            // A trailing empty element (root given with a final '/') matches anything.
            if (ri->empty() && std::next(ri) == r.end()) return true;
            return false;
        }
    return true;
}

std::string path_inside(const std::string& root, const std::string& relative, const char* what) {
    const fs::path joined = fs::path(root) / relative;
    if (!is_inside(root, joined.string()))
        throw std::runtime_error(std::string(what) + " " + joined.string() + " resolves to " +
                                 fs::weakly_canonical(joined).string() + ", outside " + root +
                                 " (a symlink points out of it)");
    return joined.string();
}

} // namespace umbra::coord
