#pragma once
// Empty-space skipping for the majorant grids: how far each empty majorant cell is from the
// nearest cell that holds anything, so a ray can leave a whole empty cube in one step instead of
// walking it cell by cell. A smoke plume's bounding box is mostly empty air (seven of ten cells
// a shadow ray crossed in bench/scenes/plume-sun-sky.json held nothing).
#include <cstdint>

namespace umbra {

// Distances are capped here (they fit a byte; a cube of 2 * 63 + 1 cells is a long step).
constexpr int kMaxEmptyReach = 64;

// For each cell of an n[0] x n[1] x n[2] box (x fastest), the chessboard distance in cells to
// the nearest cell whose majorant is positive, capped at kMaxEmptyReach; 0 for such a cell.
// A cell at distance k has every cell within k - 1 of it (a cube of 2k - 1 cells a side) empty.
// Cells outside the box count as empty: only a walk that stays inside the box may use it.
// Two raster passes of the 26-neighbour chamfer with unit weights (Rosenfeld and Pfaltz), exact
// for this metric.
// Written to out[0 .. n[0] n[1] n[2]).
void chessboard_distance(const float* majorant, const int n[3], uint8_t* out);

} // namespace umbra
