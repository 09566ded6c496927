#pragma once
#include <CLI/CLI.hpp>

namespace umbra::cli {

// umbra submit / status / watch / cancel / fetch: the client side of the farm.
void add_farm_commands(CLI::App& app);

} // namespace umbra::cli
