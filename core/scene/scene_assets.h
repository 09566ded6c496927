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

// Throws SceneError (file, JSON path, problem) for a missing file or, when `portable`, a name
// that is absolute or leaves the scene's folder (such a scene cannot be shipped as a job).
// With `available` (asset name -> local file, the farm's store), names are looked up there
// instead of on disk; `display_name` names the scene in messages.
std::vector<SceneAsset>
list_scene_assets(const std::string& scene_path, int first_frame, int last_frame, bool portable,
                  const std::map<std::string, std::string>* available = nullptr,
                  const std::string& display_name = "");

// "" when `name` is a relative path that stays inside its folder; otherwise the problem.
std::string asset_name_problem(const std::string& name);

} // namespace umbra
