#pragma once
// Scene files (JSON, see docs/scene-format.md) -> validated Scene. Every problem is a SceneError
// whose message names the file, the JSON path and the problem.
#include <memory>
#include <string>
#include <vector>

#include "core/scene/json_node.h"
#include "core/scene/scene.h"

namespace umbra {

// Changes applied after reading and before building the scene: what `--casters`, `--remove` and
// `--black` do on the command line, so a reference for SPEC §2.5 is one command away.
struct SceneEdits {
    bool override_casters = false;
    std::vector<std::string> casters; // replaces shadow_layers.casters when override_casters
    std::vector<std::string> remove;  // objects deleted from the scene
    std::vector<std::string> black;   // objects kept but purely absorbing (SPEC §2.5)
};

std::unique_ptr<Scene> load_scene(const std::string& path, const SceneEdits& edits = {});
// "a,b,,c" -> {"a", "b", "c"}: the comma-separated names of --casters.
std::vector<std::string> split_names(const std::string& list);
// `name` appears in messages; relative asset paths resolve against `base_dir`.
std::unique_ptr<Scene> load_scene_from_string(const std::string& text, const std::string& name,
                                              const std::string& base_dir,
                                              const SceneEdits& edits = {});

} // namespace umbra
