#pragma once
#include <CLI/CLI.hpp>

namespace umbra::cli {

// `umbra diff A.exr B.exr [--part NAME]... [--max-rmse X] [--max-rel Y] [--heatmap OUT.png]
// [--json]`: per-part RMSE, relative RMSE, PSNR and largest error of A against the reference B;
// exit 1 when a part exceeds a threshold or the files' parts differ, 2 when a file cannot be read.
void add_diff_command(CLI::App& app);

} // namespace umbra::cli
