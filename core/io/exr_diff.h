#pragma once
// Comparing two renders part by part, for CI renders that must fail on drift (`umbra diff`):
// RMSE, relative RMSE, PSNR and the largest error with where it is.
#include <string>
#include <vector>

#include "core/io/exr_io.h"

namespace umbra {

struct PartDiff {
    std::string name;
    bool comparable = true;   // false: missing on one side, or a different size or channel set
    std::string problem;      // why not comparable
    double rmse = 0;          // over every channel of every pixel
    double relative_rmse = 0; // rmse / RMS of the reference (B); 0 when both are black
    double psnr = 0;          // 20 log10(peak of B / rmse) in dB; infinite when identical
    double max_abs = 0;       // the largest |A - B|
    int max_x = 0, max_y = 0;
    std::string max_channel;
};

// One entry per part name found in either file (A's order, then B's extra parts).
std::vector<PartDiff> diff_exr_parts(const std::vector<ExrPartData>& a,
                                     const std::vector<ExrPartData>& b);

// |A - B| per pixel (mean over channels) of two comparable parts, as an RGB heat map: black
// (no error) through red and yellow to white (the 99th percentile of the errors and above).
Image error_heat_map(const ExrPartData& a, const ExrPartData& b);

} // namespace umbra
