#pragma once
// Where a job's files are on the coordinator: the blob store (asset name -> blob path) or, in
// shared-filesystem mode, the scene's folder read in place.
#include <map>
#include <string>

#include "coordinator/job_store.h"

namespace umbra::coord {

class Coordinator;

struct JobAssets {
    bool shared = false;
    std::string scene_path;
    std::map<std::string, std::string> map; // name -> blob path (upload mode)
};

JobAssets job_assets(Coordinator& c, const Lease& job);

} // namespace umbra::coord
