#pragma once
// Where a job's files are on the coordinator: the blob store (asset name -> blob path) or, in
// shared-filesystem mode, the scene's folder read in place.
#include <map>
#include <string>

#include "coordinator/job_store.h"

namespace umbra::coord {

// The content-addressed blob store: a blob's bytes at ROOT/ab/abcdef... by their SHA-256.
struct BlobFolder {
    std::string root;
    std::string path(const std::string& sha256) const {
        return root + "/" + sha256.substr(0, 2) + "/" + sha256;
    }
};

struct JobAssets {
    bool shared = false;
    std::string scene_path;
    std::map<std::string, std::string> map; // name -> blob path (upload mode)
};

JobAssets job_assets(const BlobFolder& blobs, const Lease& job);

// `root / relative`, after resolving every symlink that exists on the way, if it stays inside
// `root` (itself resolved); throws std::runtime_error naming `what` and the path if it does not.
// Names are checked lexically at submission; this catches a symlinked folder pointing out.
std::string path_inside(const std::string& root, const std::string& relative, const char* what);
// True if `path` (resolved) is `root` (resolved) or inside it.
bool is_inside(const std::string& root, const std::string& path);

} // namespace umbra::coord
