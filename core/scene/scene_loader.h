#pragma once
// Scene files (JSON, see docs/scene-format.md) -> validated Scene. Every problem is a SceneError
// whose message names the file, the JSON path and the problem.
#include <climits>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/scene/json_node.h"
#include "core/scene/scene.h"

namespace umbra {

// Changes applied after reading and before building the scene: what `--casters`, `--remove` and
// `--black` do on the command line, so a reference for docs/estimator.md §8 is one command away.
struct SceneEdits {
    bool override_casters = false;
    std::vector<std::string> casters; // replaces shadow_layers.casters when override_casters
    std::vector<std::string> remove;  // objects deleted from the scene
    std::vector<std::string> black;   // objects kept but purely absorbing (docs/estimator.md §8)
};

// Which frame of a sequence to build, and where its assets are.
struct LoadOptions {
    static constexpr int kFirstFrame = INT32_MIN;
    int frame = kFirstFrame; // kFirstFrame: the first of `render.frames` (1 without a range)
    // Job asset name (job_asset_name(display_name, name as written, frame pattern expanded))
    // -> local file. Set by the farm, whose assets live in a content-addressed store; null:
    // names resolve against the scene's folder.
    const std::map<std::string, std::string>* assets = nullptr;
    // Names the scene in messages instead of its path (farm blobs); with `assets`, the scene's
    // own job name, which the names it writes are relative to.
    std::string display_name;
    // Called with each asset's name just before the file is read: a process that validates
    // untrusted assets reports it, so that a crash or a limit hit can name the file.
    std::function<void(const std::string& name)> on_asset;
    // Build the scene's layout only (objects, lights, casters, layers, settings) without reading
    // any asset's contents: meshes, medium bounds and grids become unit-box stand-ins, image
    // environments constant ones. The coordinator's frame merger needs no more, and so never
    // parses what clients upload.
    bool layout_only = false;
};

// `message` with every asset's resolved path replaced by the asset's name.
std::string name_assets_in(std::string message, const std::map<std::string, std::string>& assets);

std::unique_ptr<Scene> load_scene(const std::string& path, const SceneEdits& edits = {},
                                  const LoadOptions& options = {});
// Parses scene text, turning a syntax error into "NAME:LINE:COL: not valid JSON: ...".
nlohmann::json parse_scene_text(const std::string& text, const std::string& name);
std::string read_text_file(const std::string& path); // throws SceneError naming the path
// "a,b,,c" -> {"a", "b", "c"}: the comma-separated names of --casters.
std::vector<std::string> split_names(const std::string& list);
// `name` appears in messages; relative asset paths resolve against `base_dir`.
std::unique_ptr<Scene> load_scene_from_string(const std::string& text, const std::string& name,
                                              const std::string& base_dir,
                                              const SceneEdits& edits = {},
                                              const LoadOptions& options = {});

} // namespace umbra
