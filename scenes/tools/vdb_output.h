#pragma once
// What the scene generators that write OpenVDB files share: writing beside the target and
// renaming, so a reader (a build rule, a render) sees the old file or the whole new one, never a
// partial write; and a wall-clock timer for their reports.
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <system_error>

namespace umbra_tools {

// `tool` prefixes the error messages; `compression` is OpenVDB's (io::COMPRESS_*), or -1 for
// its default.
inline bool writeGridsAtomically(const openvdb::GridCPtrVec& grids, const std::string& out,
                                 const char* tool, int compression = -1) {
    const std::filesystem::path dir = std::filesystem::path(out).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    if (ec) {
        std::fprintf(stderr, "%s: cannot create %s: %s\n", tool, dir.c_str(), ec.message().c_str());
        return false;
    }
    const std::string tmp = out + ".tmp";
    try {
        openvdb::io::File file(tmp);
        if (compression >= 0) file.setCompression(uint32_t(compression));
        file.write(grids);
        file.close();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: cannot write %s: %s\n", tool, tmp.c_str(), e.what());
        std::remove(tmp.c_str());
        return false;
    }
    if (std::rename(tmp.c_str(), out.c_str()) != 0) {
        std::perror((std::string(tool) + ": cannot rename " + tmp + " to " + out).c_str());
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

inline double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace umbra_tools
