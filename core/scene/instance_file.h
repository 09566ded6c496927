#pragma once
// Instance lists from a file (docs/scene-format.md, "Instances"): "umbra-instances 1", then one
// instance per line, the top three rows of a row-major affine matrix (12 numbers).
#include <string>
#include <string_view>
#include <vector>

#include "core/math/transform.h"

namespace umbra {

// Throws std::runtime_error "NAME:LINE: problem" (a line without 12 numbers, a singular matrix,
// more than `max_instances`).
std::vector<Transform> parse_instance_file(std::string_view text, const std::string& name,
                                           size_t max_instances);
std::vector<Transform> load_instance_file(const std::string& path, size_t max_instances);

} // namespace umbra
