// libFuzzer: arbitrary bytes as an OpenVDB density grid (and a fire's grid set), through VdbMedium
// (OpenVDB's reader, then Umbra's checks and majorant build, velocity blur's included). Every input
// ends in a medium or an exception; the library's own robustness counts. A damaged length can make
// OpenVDB ask for any amount of memory: run with ASAN_OPTIONS=allocator_may_return_null=1 so that
// ends in std::bad_alloc, as it does under the validator's address-space limit.
#include <exception>
#include <new>

#include "core/math/transform.h"
#include "core/media/vdb_medium.h"
#include "tests/fuzz/asset_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size > (1 << 17)) return 0;
    const std::string path = umbra::fuzz::write_input(data, size, "vdb");
    try {
        umbra::VdbMedium m(path, "density", 1.0f, umbra::Transform());
        (void)m;
    } catch (const std::bad_alloc&) {
    } catch (const std::exception&) {
    }
    // The same bytes as a Blender-style grid set: flame, temperature and colour beside the
    // density (seed: corpus/vdb/fire_grid_set), each read and checked like the density.
    try {
        umbra::VdbExtraGrids extra;
        extra.emission = "flame";
        extra.temperature = "temperature";
        extra.color = "color";
        extra.velocity = "velocity"; // motion blur over a half-frame shutter
        extra.shutter = {-0.25f, 0.25f};
        umbra::VdbMedium m(path, "density", 1.0f, umbra::Transform(), extra);
        (void)m.emission_at(umbra::Vec3(0.5f), 0.5f);
        (void)m.albedo_at(umbra::Vec3(0.5f), 0.5f);
        (void)m.sigma_t(umbra::Vec3(0.5f), 0.9f);
    } catch (const std::bad_alloc&) {
    } catch (const std::exception&) {
    }
    return 0;
}
