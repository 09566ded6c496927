#include "core/scene/scene_assets.h"

#include <filesystem>
#include <functional>
#include <set>

#include "core/scene/json_node.h"
#include "core/scene/scene_loader.h"
#include "core/scene/sequence.h"

namespace umbra {

namespace fs = std::filesystem;

std::string asset_name_problem(const std::string& name) {
    if (name.empty()) return "the name is empty";
    if (name.find('\0') != std::string::npos) return "the name contains a NUL byte";
    if (name.size() > 1024) return "the name is longer than 1024 bytes";
    const fs::path p(name);
    if (p.is_absolute() || name[0] == '/' || name[0] == '\\')
        return "'" + name + "' is an absolute path";
    const fs::path norm = p.lexically_normal();
    for (const auto& part : norm)
        if (part == "..") return "'" + name + "' leaves the scene's folder";
    if (norm.empty() || norm == ".") return "'" + name + "' names no file";
    return "";
}

std::string job_asset_name(const std::string& scene_name, const std::string& written) {
    return (fs::path(scene_name).parent_path() / fs::path(written)).lexically_normal().string();
}

std::vector<SceneAsset> list_scene_assets(const std::string& scene_path,
                                          const std::vector<int>& frames, bool portable,
                                          const std::map<std::string, std::string>* available,
                                          const std::string& display_name) {
    const std::string shown = display_name.empty() ? scene_path : display_name;
    const std::string text = read_text_file(scene_path);
    const nlohmann::json doc = parse_scene_text(text, shown);
    const fs::path base = fs::path(scene_path).parent_path();
    std::vector<SceneAsset> out;
    std::set<std::string> seen;
    // One file name as the scene writes it (a `#` pattern: one per frame of the range).
    auto add = [&](const nlohmann::json& value, const std::string& p) {
        const JsonNode n(value, p, shown);
        const std::string pattern = value.get<std::string>();
        const bool per_frame = has_frame_pattern(pattern);
        for (const int f : per_frame ? frames : std::vector<int>{0}) {
            const std::string name =
                fs::path(per_frame ? expand_frame_pattern(pattern, f) : pattern)
                    .lexically_normal()
                    .string();
            if (portable && fs::path(name).is_absolute())
                n.fail("'" + name +
                       "' is an absolute path (a farm job ships files named "
                       "relative to the scene; use a shared filesystem for "
                       "absolute ones)");
            if (available) {
                const std::string job_name = job_asset_name(display_name, name);
                if (const std::string problem = asset_name_problem(job_name); !problem.empty())
                    n.fail("'" + name + "': " + problem);
                if (!seen.insert(job_name).second) continue;
                const auto found = available->find(job_name);
                if (found == available->end())
                    n.fail("asset '" + job_name + "' was not submitted with the job" +
                           (per_frame ? " (frame " + std::to_string(f) + ")" : ""));
                out.push_back({job_name, found->second, p});
                continue;
            }
            if (!seen.insert(name).second) continue;
            const fs::path full =
                fs::path(name).is_absolute() ? fs::path(name) : (base / name).lexically_normal();
            if (!fs::is_regular_file(full))
                n.fail("file not found: " + full.string() +
                       (per_frame ? " (frame " + std::to_string(f) + ")" : ""));
            out.push_back({name, full.string(), p});
        }
    };
    std::function<void(const nlohmann::json&, const std::string&)> walk =
        [&](const nlohmann::json& j, const std::string& path) {
            if (j.is_object()) {
                for (auto it = j.begin(); it != j.end(); ++it) {
                    const std::string p = path.empty() ? it.key() : path + "." + it.key();
                    if ((it.key() == "file" || it.key() == "texture") && it.value().is_string()) {
                        add(it.value(), p);
                    } else if (it.key() == "motion_files" && it.value().is_array()) {
                        // A deforming mesh's files, one per motion step.
                        for (size_t i = 0; i < it.value().size(); ++i)
                            if (it.value()[i].is_string())
                                add(it.value()[i], p + "[" + std::to_string(i) + "]");
                    } else {
                        walk(it.value(), p);
                    }
                }
            } else if (j.is_array()) {
                for (size_t i = 0; i < j.size(); ++i)
                    walk(j[i], path + "[" + std::to_string(i) + "]");
            }
        };
    walk(doc, "");
    return out;
}

} // namespace umbra
