// Render benchmark: renders a scene (default: cornell-smoke) and reports time, samples/s, rays/s
// and peak memory, then measures Embree's raw rtcIntersect1 rate on the same geometry with
// random rays, so the renderer's ray rate can be read as a fraction of pure traversal.
// Both are measured in the same run, single-threaded, so the ratio is robust to machine noise.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <embree3/rtcore.h>
#include <openvdb/openvdb.h>
#include <set>
#include <string>
#include <sys/resource.h>
#include <tbb/parallel_for.h>

#include "core/geometry/accel.h"
#include "core/render/frame_output.h"
#include "core/media/vdb_medium.h"
#include "core/render/render_frame.h"
#include "core/sampling/rng.h"
#include "core/sampling/warp.h"
#include "core/scene/scene_loader.h"

using namespace umbra;
using Clock = std::chrono::steady_clock;

static double peak_rss_mb() {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    return double(ru.ru_maxrss) / 1024.0; // Linux reports KiB
}

static double current_rss_mb() {
    FILE* f = std::fopen("/proc/self/statm", "r");
    long pages = 0, resident = 0;
    if (f) {
        if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
        std::fclose(f);
    }
    return double(resident) * 4096.0 / (1024.0 * 1024.0);
}

// Random rays from inside the scene's bounds in uniform directions, through raw Embree.
static double raw_embree_rays_per_second(const Scene& scene, uint64_t n_rays) {
    RTCDevice dev = rtcNewDevice("verbose=0");
    RTCScene rs = rtcNewScene(dev);
    rtcSetSceneBuildQuality(rs, RTC_BUILD_QUALITY_HIGH);
    Bounds3 b;
    for (const SceneObject& o : scene.objects) {
        if (!o.mesh) continue;
        RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
        float* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, o.mesh->positions.size()));
        for (size_t i = 0; i < o.mesh->positions.size(); ++i) {
            std::memcpy(vb + 3 * i, &o.mesh->positions[i], 12);
            b.extend(o.mesh->positions[i]);
        }
        unsigned* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, o.mesh->triangle_count()));
        std::memcpy(ib, o.mesh->indices.data(), o.mesh->indices.size() * 4);
        rtcCommitGeometry(g);
        rtcAttachGeometry(rs, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(rs);
    Pcg32 rng(7, 7);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    uint64_t hits = 0;
    const auto t0 = Clock::now();
    for (uint64_t i = 0; i < n_rays; ++i) {
        const Vec3 o = b.lo + (b.hi - b.lo) * Vec3(rng.uniform(), rng.uniform(), rng.uniform());
        const Vec3 d = sample_uniform_sphere({rng.uniform(), rng.uniform()});
        RTCRayHit rh;
        rh.ray.org_x = o.x, rh.ray.org_y = o.y, rh.ray.org_z = o.z;
        rh.ray.dir_x = d.x, rh.ray.dir_y = d.y, rh.ray.dir_z = d.z;
        rh.ray.tnear = 0, rh.ray.tfar = 1e30f, rh.ray.time = 0, rh.ray.mask = ~0u;
        rh.ray.id = 0, rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(rs, &ctx, &rh);
        hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    }
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    rtcReleaseScene(rs);
    rtcReleaseDevice(dev);
    if (hits == 0) std::fprintf(stderr, "warning: no random ray hit the geometry\n");
    return double(n_rays) / secs;
}

int main(int argc, char** argv) {
    std::string scene_path = std::string(UMBRA_SOURCE_DIR) + "/scenes/cornell-smoke/scene.json";
    int spp = 16, res = 128, threads = 1;
    std::string casters = "-"; // "-": the scene's own
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> const char* {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "umbra_bench: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "--scene")
            scene_path = next();
        else if (a == "--spp")
            spp = std::atoi(next());
        else if (a == "--resolution")
            res = std::atoi(next());
        else if (a == "--threads")
            threads = std::atoi(next());
        else if (a == "--casters")
            casters = next();
        else if (a == "--sparse-majorants")
            // Every VDB's majorants in bricks, whatever its size (the dense grid otherwise
            // serves up to 16 M cells): the two stores side by side on one grid.
            VdbMedium::force_sparse_majorants(true);
        else {
            std::fprintf(stderr, "usage: umbra_bench [--scene S] [--spp N] [--resolution N] "
                                 "[--threads N] [--casters a,b|\"\"] [--sparse-majorants]\n");
            return 2;
        }
    }
    // Fixed costs that do not grow with the scene (Embree's device, OpenVDB's type registry,
    // TBB's worker threads) are paid before the baseline, so the growth measures the scene.
    openvdb::initialize();
    { Accel warm_up; }
    tbb::parallel_for(0, 64, [](int) {});
    const double rss_base = current_rss_mb();
    std::unique_ptr<Scene> scene;
    try {
        SceneEdits edits;
        if (casters != "-") {
            edits.override_casters = true;
            edits.casters = split_names(casters);
        }
        scene = load_scene(scene_path, edits);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra_bench: %s\n", e.what());
        return 2;
    }
    scene->settings.spp = spp;
    scene->camera.set_resolution(res, res);

    // What the scene needs to hold in memory: meshes, density grids, the frame's sums.
    double scene_bytes = 0;
    for (const SceneObject& o : scene->objects)
        if (o.mesh)
            scene_bytes += double(o.mesh->positions.size() * 12 + o.mesh->indices.size() * 4);
    double vdb_bytes = 0;
    std::set<const Medium*> counted; // a medium shared by instances or objects is held once
    for (const auto& m : scene->media)
        if (const auto* v = dynamic_cast<const VdbMedium*>(m.get()); v && counted.insert(v).second)
            vdb_bytes += double(v->memory_bytes());
    scene_bytes += vdb_bytes;
    const double frame_bytes =
        double(res) * res * scene->layer_layout.channels() * (8 + 4) + double(res) * res * 4;
    const double rss_loaded = current_rss_mb();

    // Raw Embree is measured before and after the render and averaged, so a drift in the shared
    // machine's load during the run biases the ratio less.
    const double raw_before = raw_embree_rays_per_second(*scene, 2000000);
    FrameOptions fo;
    fo.threads = threads;
    fo.tile_size = 32;
    const auto t0 = Clock::now();
    const FrameBuffer fb = render_frame(*scene, fo);
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const Image img = fb.resolve(frame_channel_names(*scene));
    const RenderStats& st = fb.stats();
    const double peak = peak_rss_mb();
    const double rays = double(st.rays + st.shadow_rays);
    std::printf("scene            %s\n", scene_path.c_str());
    std::printf("settings         %dx%d, %d spp, %d thread(s), %d casters, %d layers\n", res, res,
                spp, threads, int(scene->shadow_layers.casters.size()),
                scene->layer_layout.num_layers());
    std::printf("render time      %.3f s\n", secs);
    std::printf("samples/s        %.0f\n", double(st.samples) / secs);
    std::printf("rays/s           %.0f  (%llu closest-hit + %llu shadow)\n", rays / secs,
                (unsigned long long)st.rays, (unsigned long long)st.shadow_rays);
    std::printf("density lookups  %.0f /s\n", double(st.density_lookups) / secs);
    std::printf("zero-radiance    %.1f %%\n",
                100.0 * double(st.zero_radiance_paths) / double(st.samples));

    const double raw = 0.5 * (raw_before + raw_embree_rays_per_second(*scene, 2000000));
    std::printf("embree raw       %.0f rtcIntersect1/s (random rays, same geometry, 1 thread)\n",
                raw);
    std::printf("ray-rate ratio   %.1f %% of raw Embree%s\n", 100.0 * (rays / secs) / raw / threads,
                threads > 1 ? " (per thread)" : "");
    std::printf("vdb media        %.1f MB (grids and majorants)\n", vdb_bytes / 1048576.0);
    std::printf("memory           peak RSS %.1f MB; base %.1f MB, after load %.1f MB\n", peak,
                rss_base, rss_loaded);
    std::printf("memory budget    scene+VDB+frame %.2f MB; growth over base %.1f MB (%.2fx)\n",
                (scene_bytes + frame_bytes) / 1048576.0, peak - rss_base,
                (peak - rss_base) / ((scene_bytes + frame_bytes) / 1048576.0));
    (void)img;
    return 0;
}
