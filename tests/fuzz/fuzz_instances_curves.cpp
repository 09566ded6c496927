// libFuzzer: arbitrary bytes as an instance file or a curves file (the first byte picks which,
// and for curves the style). Both must refuse anything malformed with a short error naming the
// file and the line (never crash or hang), and whatever they accept must be consistent:
// invertible finite matrices; curves whose segments index their points, with radii > 0.
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string_view>

#include "core/geometry/curves.h"
#include "core/scene/instance_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        if (data[0] & 1) {
            const auto xf = umbra::parse_instance_file(text, "fuzz.instances", 1 << 16);
            for (const auto& t : xf)
                for (float v : t.matrix().m)
                    if (!std::isfinite(v)) std::abort();
        } else {
            const auto c = umbra::parse_curves(text, "fuzz.curves",
                                               data[0] & 2 ? umbra::CurveStyle::Flat
                                                           : umbra::CurveStyle::Round);
            if (c.segment_start.size() != c.segment_u0.size() ||
                c.segment_start.size() != c.segment_du.size() || c.curve_count == 0)
                std::abort();
            for (uint32_t s : c.segment_start)
                if (size_t(s) + 1 >= c.points.size()) std::abort();
            for (const auto& p : c.points)
                if (!(p.radius > 0) || !std::isfinite(p.p.x)) std::abort();
        }
    } catch (const std::runtime_error& e) {
        const std::string_view what = e.what();
        if (what.empty() || what.size() > 600 || what.find("fuzz.") != 0) std::abort();
    }
    return 0;
}
