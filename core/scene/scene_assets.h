#pragma once
// The files a scene references (every `file` value, keyframed or not, with frame patterns
// expanded over the frames asked for): what `umbra submit` uploads and a worker fetches.
#include <map>
#include <string>
#include <vector>

namespace umbra {

struct SceneAsset {
    std::string name;      // as written in the scene, frame pattern expanded, lexically normal
    std::string path;      // the local file it resolves to
    std::string json_path; // where the scene names it, for messages
};

// Throws SceneError (file, JSON path, problem) for a missing file or, when `portable`, an
// absolute name (such a scene cannot be shipped as a job: names are relative to the scene).
// With `available` (job asset name -> local file, the farm's store), names are looked up there
// instead of on disk, by job_asset_name(display_name, name), and a name that leaves the job's
// root is refused; `display_name` is then the scene's own job name, and names it in messages.
// The returned names are job names when `available` is given, otherwise as written.
// Per-frame names (`#` patterns) are listed for each of `frames`.
std::vector<SceneAsset>
list_scene_assets(const std::string& scene_path, const std::vector<int>& frames, bool portable,
                  const std::map<std::string, std::string>* available = nullptr,
                  const std::string& display_name = "");

// A job ships its files under one root: the scene is a name there (e.g. "shots/a/scene.json")
// and what it writes ("../cache/smoke.vdb") resolves against its folder there
// ("shots/cache/smoke.vdb"), lexically. Not checked: see asset_name_problem().
std::string job_asset_name(const std::string& scene_name, const std::string& written);

// "" when `name` is a relative path that stays inside its folder; otherwise the problem.
std::string asset_name_problem(const std::string& name);

} // namespace umbra
