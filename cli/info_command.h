#pragma once
#include <CLI/CLI.hpp>

namespace umbra::cli {

// `umbra info FILE.exr [--json]`: what a frame holds — parts, caster sets, per-layer energy,
// metadata.
void add_info_command(CLI::App& app);

} // namespace umbra::cli
