// libFuzzer: arbitrary bytes as a scene file. Every input must end in a scene or a SceneError
// (or another std::exception with a message) — never a crash, a hang or undefined behaviour.
// Assets resolve through an empty map, so no input makes the parser open a file.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <map>
#include <string>

#include "core/scene/scene_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size > (1 << 16)) return 0; // real scenes are small; big inputs only slow the search
    const std::string text(reinterpret_cast<const char*>(data), size);
    static const std::map<std::string, std::string> no_files;
    umbra::LoadOptions options;
    options.assets = &no_files;
    try {
        auto scene = umbra::load_scene_from_string(text, "fuzz.json", "/nonexistent", {}, options);
        (void)scene;
    } catch (const std::exception&) {
        // A clear refusal is the expected outcome for most inputs.
    }
    return 0;
}
