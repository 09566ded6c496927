#pragma once
// Animated scenes (docs/scene-format.md, "Sequences"): a frame range, per-frame asset names with
// `#` runs for the frame number (`smoke.####.vdb`), and keyframed values. Keyframes are resolved
// on the JSON document before the scene is read, so any value can be animated and the reader
// itself knows nothing of time.
#include <nlohmann/json.hpp>
#include <string>

namespace umbra {

struct FrameRange {
    int first = 1, last = 1;
    int step = 1;          // render.frame_step: a sequence renders first, first + step, ...
    bool declared = false; // false: the scene has no `render.frames`; any frame is allowed
    int count() const { return last - first + 1; }
};

// Replaces each run of '#' with the frame number zero-padded to the run's length:
// "smoke.####.vdb" at frame 7 -> "smoke.0007.vdb". Negative frames keep their sign.
std::string expand_frame_pattern(const std::string& pattern, int frame);
bool has_frame_pattern(const std::string& s);

// `render.frames` of a document ([first, last]); throws SceneError naming `file` when malformed.
FrameRange read_frame_range(const nlohmann::json& doc, const std::string& file);

// Returns `doc` with every keyframed value {"keyframes": [{"frame": F, "value": V}, ...]}
// replaced by its value at `frame` (which may fall between frames: motion blur asks for the
// values at its motion steps): linear interpolation of every number between the two
// surrounding keyframes, held constant before the first and after the last; booleans hold a
// keyframe's value until the next keyframe's frame. Keyframe frames may be fractional. Keyframe values must
// have the same structure (keys, array lengths, strings); a SceneError names the JSON path of a
// mismatch.
nlohmann::json resolve_keyframes(const nlohmann::json& doc, double frame, const std::string& file);

} // namespace umbra
