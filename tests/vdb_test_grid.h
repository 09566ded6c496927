#pragma once
// Tests' OpenVDB files: a density grid of the given voxels (background 0), written to `path`.
// Only for tests that include OpenVDB already (its headers are heavy).
#include <openvdb/openvdb.h>
#include <string>
#include <utility>
#include <vector>

namespace umbra::test {

inline std::string write_density_grid(const std::string& path,
                                      const std::vector<std::pair<openvdb::Coord, float>>& voxels) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    auto acc = grid->getAccessor();
    for (const auto& [c, v] : voxels) acc.setValue(c, v);
    openvdb::io::File f(path);
    f.write({grid});
    f.close();
    return path;
}

} // namespace umbra::test
