#pragma once
#include <CLI/CLI.hpp>

namespace umbra::cli {

// `umbra render`: local single-node rendering through the same tile-task path as the farm.
void add_render_command(CLI::App& app);

} // namespace umbra::cli
