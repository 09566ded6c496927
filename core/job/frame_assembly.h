#pragma once
// The last step of a frame, shared by the local renderer and the coordinator: tile results,
// merged in the frame's canonical task order, become the frame's multi-part EXR.
#include <map>
#include <string>

#include "core/film/frame_buffer.h"
#include "core/render/frame_output.h"
#include "core/scene/scene.h"

namespace umbra {

FrameBuffer make_frame_buffer(const Scene& scene);

// Resolves the merged frame (layers sparse: the frame is never dense) and writes it to `path`
// (temporary name, then rename). `seconds` is the frame's render time as the user saw it;
// `extra` goes into every part's header.
ResolvedFrame write_assembled_frame(const std::string& path, const Scene& scene,
                                    const FrameBuffer& fb, double seconds,
                                    const std::map<std::string, std::string>& extra);

} // namespace umbra
