#include "cli/render_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "cli/job_options.h"
#include "cli/progress.h"
#include "core/io/png_io.h"
#include "core/job/local_job.h"
#include "core/render/frame_output.h"
#include "core/scene/scene_assets.h"
#include "core/scene/scene_loader.h"

namespace umbra::cli {
namespace {

struct RenderArgs {
    std::string scene;
    std::string output;
    JobOptions job; // shared with umbra submit
    int threads = 0;
    bool quiet = false;
    bool no_preview = false;
};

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

void write_previews(const std::string& out, const Scene& scene, const ResolvedFrame& img,
                    std::string* written) {
    std::string png = std::filesystem::path(out).replace_extension(".png").string();
    write_png_preview(png, img.base);
    *written = png;
    // One preview per shadow layer while there are few of them (a 1023-layer render should not
    // litter the folder); the EXR holds them all.
    const auto parts = layer_part_names(scene);
    if (parts.size() <= 7)
        for (size_t i = 0; i < parts.size(); ++i) {
            const std::string lp =
                std::filesystem::path(out).replace_extension("").string() + "." + parts[i] + ".png";
            write_png_preview(lp, img.layer_image(int(i) + 1));
            *written += ", " + lp;
        }
}

int run_render(const RenderArgs& a) {
    JobSpec spec;
    std::string err;
    if (!job_spec_from_options(a.job, &spec, &err)) {
        std::fprintf(stderr, "umbra: error: %s\n", err.c_str());
        return 2;
    }
    spec.output = a.output;
    if (spec.output.empty()) spec.output = std::filesystem::path(a.scene).stem().string() + ".exr";
    const unsigned threads =
        a.threads > 0 ? unsigned(a.threads) : std::max(1u, std::thread::hardware_concurrency());
    // Load the first frame up front: a bad scene, or a missing per-frame asset, fails before
    // anything is rendered.
    std::unique_ptr<Scene> scene;
    try {
        scene = load_job_frame(a.scene, spec, spec.first_frame, nullptr, int(threads), false);
        resolve_job_spec(spec, scene->frames);
        if (spec.last_frame > spec.first_frame) list_scene_assets(a.scene, spec.frames(), false);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra: error: %s\n", e.what());
        return 2;
    }
    for (int f : {spec.first_frame, spec.last_frame}) {
        const std::filesystem::path dir =
            std::filesystem::path(frame_output_path(spec.output, f)).parent_path();
        if (!dir.empty() && !std::filesystem::is_directory(dir)) {
            std::fprintf(stderr, "umbra: error: output folder '%s' does not exist\n", dir.c_str());
            return 2;
        }
    }
    const int nframes = int(spec.frame_count());
    const std::string every =
        spec.frame_step > 1 ? ", every " + std::to_string(spec.frame_step) + "th" : "";
    if (!a.quiet)
        std::fprintf(stderr,
                     "umbra: rendering %s: %d frame%s (%d-%d%s), %dx%d, %d spp, %u threads, %dpx "
                     "tiles, %d casters, %d layers\n",
                     a.scene.c_str(), nframes, nframes == 1 ? "" : "s", spec.first_frame,
                     spec.last_frame, every.c_str(), scene->camera.width, scene->camera.height,
                     scene->settings.spp, threads, spec.tile,
                     int(scene->shadow_layers.casters.size()), scene->layer_layout.num_layers());
    Progress progress("render", a.quiet);
    int status = 0;
    RenderStats total;
    double total_secs = 0;
    LocalJobHooks hooks;
    hooks.on_frame_start = [&](const Scene& s) {
        if (!a.quiet && nframes > 1) progress.set_label("frame " + std::to_string(s.frame));
        if (!a.quiet && !s.shadow_layers.disabled_layers.empty())
            std::fprintf(stderr, "umbra: bootstrap pass (%d spp) disabled %d layers\n",
                         s.shadow_layers.bootstrap_spp,
                         int(s.shadow_layers.disabled_layers.size()));
    };
    hooks.on_progress = [&](size_t d, size_t t) { progress.update(d, t); };
    hooks.on_frame_done = [&](const Scene& s, const std::string& path, const ResolvedFrame& img,
                              const RenderStats& st, double secs) {
        progress.finish();
        total.add(st);
        total_secs += secs;
        std::string png;
        if (!a.no_preview) write_previews(path, s, img, &png);
        if (!a.quiet)
            std::fprintf(stderr, "umbra: wrote %s%s%s\n", path.c_str(), png.empty() ? "" : " and ",
                         png.c_str());
        // What the layers cost: their non-zero pixels, against W x H x layers held densely.
        if (!a.quiet && img.num_layers > 0) {
            const double dense = double(img.width) * img.height * img.num_layers;
            std::fprintf(stderr, "umbra: %d layers, %s non-zero layer pixels (%.2f%% of dense)\n",
                         img.num_layers, fmt_rate(double(img.pixel.size())).c_str(),
                         100.0 * double(img.pixel.size()) / dense);
        }
    };
    try {
        run_local_job(a.scene, spec, int(threads), hooks, std::move(scene));
    } catch (const std::exception& e) {
        progress.finish();
        std::fprintf(stderr, "umbra: error: %s\n", e.what());
        status = 1;
    }
    if (status == 0 && !a.quiet) {
        const RenderStats& st = total;
        const double secs = total_secs;
        const double zrp =
            st.samples ? 100.0 * double(st.zero_radiance_paths) / double(st.samples) : 0;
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
    }
    return status;
}

} // namespace

void add_render_command(CLI::App& app) {
    auto args = std::make_shared<RenderArgs>();
    CLI::App* cmd = app.add_subcommand(
        "render", "Render a scene locally into a multi-part EXR (+ PNG preview)");
    cmd->add_option("scene", args->scene, "Scene file (JSON)")->required();
    cmd->add_option("-o,--output", args->output,
                    "Output EXR path; #### is replaced by the frame number (default: "
                    "SCENE_NAME.exr)");
    add_job_options(cmd, args->job, 32);
    cmd->add_option("--threads", args->threads, "Worker threads (default: all cores)")
        ->check(CLI::Range(1, 4096));
    cmd->add_flag("-q,--quiet", args->quiet, "No progress or summary");
    cmd->add_flag("--no-preview", args->no_preview, "Do not write the PNG preview");
    cmd->final_callback([args] { throw CLI::RuntimeError(run_render(*args)); });
}

} // namespace umbra::cli
