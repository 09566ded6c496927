#pragma once
// Scene files (JSON, see docs/scene-format.md) -> validated Scene. Every problem is a SceneError
// whose message names the file, the JSON path and the problem.
#include <memory>
#include <string>

#include "core/scene/json_node.h"
#include "core/scene/scene.h"

namespace umbra {

std::unique_ptr<Scene> load_scene(const std::string& path);
// `name` appears in messages; relative asset paths resolve against `base_dir`.
std::unique_ptr<Scene> load_scene_from_string(const std::string& text, const std::string& name,
                                              const std::string& base_dir);

} // namespace umbra
