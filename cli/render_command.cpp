#include "cli/render_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "cli/progress.h"
#include "core/io/frame_output.h"
#include "core/io/png_io.h"
#include "core/render/bootstrap.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"

namespace umbra::cli {
namespace {

struct RenderArgs {
    std::string scene;
    std::string output;
    int spp = 0;
    std::string resolution;
    int threads = 0;
    int tile = 32;
    long long seed = -1;
    bool quiet = false;
    bool no_preview = false;
    std::string casters;
    bool casters_given = false;
    std::vector<std::string> remove, black;
};

bool parse_resolution(const std::string& s, int* w, int* h) {
    int a = 0, b = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &x, &b, &extra) != 3 || (x != 'x' && x != 'X'))
        return false;
    if (a < 1 || b < 1 || a > 16384 || b > 16384) return false;
    *w = a, *h = b;
    return true;
}

std::string fmt_rate(double v) {
    char buf[32];
    if (v >= 1e9)
        snprintf(buf, sizeof buf, "%.2f G", v / 1e9);
    else if (v >= 1e6)
        snprintf(buf, sizeof buf, "%.2f M", v / 1e6);
    else if (v >= 1e3)
        snprintf(buf, sizeof buf, "%.2f k", v / 1e3);
    else
        snprintf(buf, sizeof buf, "%.0f ", v);
    return buf;
}

int run_render(const RenderArgs& a) {
    std::unique_ptr<Scene> scene;
    try {
        SceneEdits edits;
        edits.remove = a.remove;
        edits.black = a.black;
        if (a.casters_given) {
            edits.override_casters = true;
            edits.casters = split_names(a.casters);
        }
        scene = load_scene(a.scene, edits);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra: error: %s\n", e.what());
        return 2;
    }
    if (a.spp > 0) scene->settings.spp = a.spp;
    if (!a.resolution.empty()) {
        int w, h;
        if (!parse_resolution(a.resolution, &w, &h)) {
            std::fprintf(stderr, "umbra: error: --resolution '%s': expected WxH, e.g. 256x256\n",
                         a.resolution.c_str());
            return 2;
        }
        scene->camera.set_resolution(w, h);
    }
    if (a.seed >= 0) scene->settings.seed = uint64_t(a.seed);

    std::string out = a.output;
    if (out.empty()) out = std::filesystem::path(a.scene).stem().string() + ".exr";
    const std::filesystem::path out_dir = std::filesystem::path(out).parent_path();
    if (!out_dir.empty() && !std::filesystem::is_directory(out_dir)) {
        std::fprintf(stderr, "umbra: error: output folder '%s' does not exist\n", out_dir.c_str());
        return 2;
    }

    const unsigned threads =
        a.threads > 0 ? unsigned(a.threads) : std::max(1u, std::thread::hardware_concurrency());
    if (!a.quiet)
        std::fprintf(
            stderr,
            "umbra: rendering %s: %dx%d, %d spp, %u threads, %dpx tiles, %d casters, %d layers\n",
            a.scene.c_str(), scene->camera.width, scene->camera.height, scene->settings.spp,
            threads, a.tile, int(scene->shadow_layers.casters.size()),
            scene->layer_layout.num_layers());
    if (scene->shadow_layers.bootstrap_spp > 0 && scene->shadow_layers.prune_threshold > 0) {
        const int n = bootstrap_prune_layers(*scene, int(threads));
        if (!a.quiet)
            std::fprintf(stderr, "umbra: bootstrap pass (%d spp) disabled %d of %d layers\n",
                         scene->shadow_layers.bootstrap_spp, n,
                         n + scene->layer_layout.num_layers());
    }
    Progress progress("render", a.quiet);
    FrameOptions fo;
    fo.threads = int(threads);
    fo.tile_size = a.tile;
    fo.on_progress = [&](size_t d, size_t t) { progress.update(d, t); };
    const auto start = std::chrono::steady_clock::now();
    const FrameBuffer fb = render_frame(*scene, fo);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress.finish();

    const Image img = fb.resolve(frame_channel_names(*scene));
    const RenderStats& st = fb.stats();
    const double zrp = st.samples ? 100.0 * double(st.zero_radiance_paths) / double(st.samples) : 0;
    FrameMetadata meta;
    meta.render_seconds = secs;
    meta.stats = st;
    meta.extra["umbra/scene"] = a.scene;
    try {
        write_frame_exr(out, *scene, img, meta);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra: error: %s\n", e.what());
        return 1;
    }
    std::string png;
    if (!a.no_preview) {
        png = std::filesystem::path(out).replace_extension(".png").string();
        try {
            write_png_preview(png, img);
            // One preview per shadow layer while there are few of them (a 1023-layer render
            // should not litter the folder); the EXR holds them all.
            const auto parts = layer_part_names(*scene);
            if (parts.size() <= 7)
                for (size_t i = 0; i < parts.size(); ++i) {
                    const int ch = LayerLayout::channel(int(i) + 1);
                    const std::string lp =
                        std::filesystem::path(out).replace_extension("").string() + "." + parts[i] +
                        ".png";
                    write_png_preview(lp, img, ch, ch + 1, ch + 2);
                    png += ", " + lp;
                }
        } catch (const std::exception& e) {
            std::fprintf(stderr, "umbra: error: %s\n", e.what());
            return 1;
        }
    }
    if (!a.quiet) {
        const double rays = double(st.rays + st.shadow_rays);
        std::fprintf(
            stderr,
            "umbra: done in %.2fs: %s samples/s, %s rays/s (%llu rays, %llu shadow rays), "
            "%.1f%% zero-radiance paths%s\n",
            secs, fmt_rate(double(st.samples) / secs).c_str(), fmt_rate(rays / secs).c_str(),
            (unsigned long long)st.rays, (unsigned long long)st.shadow_rays, zrp,
            st.invalid_samples
                ? (", " + std::to_string(st.invalid_samples) + " invalid samples dropped").c_str()
                : "");
        std::fprintf(stderr, "umbra: wrote %s%s%s\n", out.c_str(), png.empty() ? "" : " and ",
                     png.c_str());
    }
    return 0;
}

} // namespace

void add_render_command(CLI::App& app) {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* cmd = app.add_subcommand(
        "render", "Render a scene locally into a multi-part EXR (+ PNG preview)");
    cmd->add_option("scene", args->scene, "Scene file (JSON)")->required();
    cmd->add_option("-o,--output", args->output, "Output EXR path (default: SCENE_NAME.exr)");
    cmd->add_option("--spp", args->spp, "Samples per pixel (overrides the scene)")
        ->check(CLI::Range(1, 1 << 20));
    cmd->add_option("--resolution", args->resolution, "Resolution WxH (overrides the scene)");
    cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)")
        ->check(CLI::Range(1, 4096));
    cmd->add_option("--tile", args->tile, "Tile size in pixels")->check(CLI::Range(1, 16384));
    cmd->add_option("--seed", args->seed, "Sampler seed (overrides the scene)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option(
           "--casters", args->casters,
           "Comma-separated shadow casters, replacing the scene's (\"\" = none: a standard render)")
        ->each([args](const std::string&) { args->casters_given = true; });
    cmd->add_option("--remove", args->remove, "Delete this object (repeatable)")->take_all();
    cmd->add_option("--black", args->black, "Make this object purely absorbing (repeatable)")
        ->take_all();
    cmd->add_flag("-q,--quiet", args->quiet, "No progress or summary");
    cmd->add_flag("--no-preview", args->no_preview, "Do not write the PNG preview");
    cmd->final_callback([args] { throw CLI::RuntimeError(run_render(*args)); });
}

} // namespace umbra::cli
