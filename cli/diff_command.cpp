#include "cli/diff_command.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/io/exr_diff.h"
#include "core/io/png_io.h"

namespace umbra::cli {
namespace {

struct DiffArgs {
    std::string a, b, heatmap;
    std::vector<std::string> parts;
    double max_rmse = -1, max_rel = -1;
    bool json = false;
};

std::string percent(double v) {
    if (std::isinf(v)) return "inf";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f%%", 100 * v);
    return buf;
}

// Part by part, one pair in memory at a time (A's parts in order, then B's extra ones): frames
// of a thousand layers are never read whole.
std::vector<PartDiff> diff_files(const ExrFile& fa, const ExrFile& fb) {
    std::vector<std::string> names;
    for (int i = 0; i < fa.parts(); ++i) names.push_back(fa.header(i).name);
    for (int i = 0; i < fb.parts(); ++i)
        if (fa.find(fb.header(i).name) < 0) names.push_back(fb.header(i).name);
    std::vector<PartDiff> out;
    for (const std::string& n : names) {
        std::vector<ExrPartData> pa, pb;
        if (const int i = fa.find(n); i >= 0) pa.push_back(fa.read(i));
        if (const int i = fb.find(n); i >= 0) pb.push_back(fb.read(i));
        for (PartDiff& d : diff_exr_parts(pa, pb)) out.push_back(std::move(d));
    }
    return out;
}

int run_diff(const DiffArgs& a) {
    std::unique_ptr<ExrFile> fa, fb;
    std::vector<PartDiff> diffs;
    try {
        fa = std::make_unique<ExrFile>(a.a);
        fb = std::make_unique<ExrFile>(a.b);
        diffs = diff_files(*fa, *fb);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra: error: %s\n", e.what());
        return 2;
    }
    if (!a.parts.empty()) {
        std::vector<PartDiff> picked;
        for (const std::string& name : a.parts) {
            bool found = false;
            for (const PartDiff& d : diffs)
                if (d.name == name) picked.push_back(d), found = true;
            if (!found) {
                std::fprintf(stderr, "umbra: error: --part %s: no such part in %s or %s\n",
                             name.c_str(), a.a.c_str(), a.b.c_str());
                return 2;
            }
        }
        diffs = picked;
    }
    int failing = 0;
    std::vector<std::string> verdicts;
    for (const PartDiff& d : diffs) {
        std::string v = "ok";
        if (!d.comparable)
            v = "DIFFERENT: " + d.problem;
        else if (a.max_rmse >= 0 && d.rmse > a.max_rmse)
            v = "EXCEEDS --max-rmse " + std::to_string(a.max_rmse);
        else if (a.max_rel >= 0 && d.relative_rmse > a.max_rel)
            v = "EXCEEDS --max-rel " + percent(a.max_rel);
        failing += v != "ok";
        verdicts.push_back(v);
    }
    // The heat map shows the first failing comparable part (else the first comparable one).
    if (!a.heatmap.empty()) {
        const PartDiff* shown = nullptr;
        for (size_t i = 0; i < diffs.size(); ++i)
            if (diffs[i].comparable && (verdicts[i] != "ok" || !shown)) {
                shown = &diffs[i];
                if (verdicts[i] != "ok") break;
            }
        if (shown) {
            try {
                const ExrPartData x = fa->read(fa->find(shown->name));
                const ExrPartData y = fb->read(fb->find(shown->name));
                write_png_preview(a.heatmap, error_heat_map(x, y));
            } catch (const std::exception& e) {
                std::fprintf(stderr, "umbra: error: %s\n", e.what());
                return 2;
            }
        }
    }
    if (a.json) {
        nlohmann::json j;
        j["a"] = a.a;
        j["b"] = a.b;
        j["parts"] = nlohmann::json::array();
        for (size_t i = 0; i < diffs.size(); ++i) {
            const PartDiff& d = diffs[i];
            nlohmann::json p;
            p["name"] = d.name;
            p["comparable"] = d.comparable;
            if (d.comparable) {
                p["rmse"] = d.rmse;
                p["relative_rmse"] = std::isinf(d.relative_rmse) ? -1 : d.relative_rmse;
                p["psnr_db"] = std::isinf(d.psnr) ? -1 : d.psnr;
                p["max_abs"] = d.max_abs;
                p["max_at"] = {d.max_x, d.max_y, d.max_channel};
            } else {
                p["problem"] = d.problem;
            }
            p["verdict"] = verdicts[i];
            j["parts"].push_back(p);
        }
        j["failing"] = failing;
        std::printf("%s\n", j.dump(2).c_str());
        return failing ? 1 : 0;
    }
    std::printf("umbra diff: %s against the reference %s\n", a.a.c_str(), a.b.c_str());
    std::printf("%-28s %11s %10s %9s  %-30s %s\n", "part", "RMSE", "rel RMSE", "PSNR dB",
                "largest |A-B| at (x, y) channel", "verdict");
    for (size_t i = 0; i < diffs.size(); ++i) {
        const PartDiff& d = diffs[i];
        if (!d.comparable) {
            std::printf("%-28s %11s %10s %9s  %-30s %s\n", d.name.c_str(), "-", "-", "-", "-",
                        verdicts[i].c_str());
            continue;
        }
        char psnr[16], where[64];
        if (std::isinf(d.psnr))
            std::snprintf(psnr, sizeof psnr, "identical");
        else
            std::snprintf(psnr, sizeof psnr, "%.1f", d.psnr);
        std::snprintf(where, sizeof where, "%.4g at (%d, %d) %s", d.max_abs, d.max_x, d.max_y,
                      d.max_channel.c_str());
        std::printf("%-28s %11.4g %10s %9s  %-30s %s\n", d.name.c_str(), d.rmse,
                    percent(d.relative_rmse).c_str(), psnr, where, verdicts[i].c_str());
    }
    if (failing)
        std::printf("result: %d of %zu part%s differ beyond the thresholds%s\n", failing,
                    diffs.size(), diffs.size() == 1 ? "" : "s",
                    a.heatmap.empty() ? "" : ("; heat map: " + a.heatmap).c_str());
    else
        std::printf("result: all %zu part%s within the thresholds\n", diffs.size(),
                    diffs.size() == 1 ? "" : "s");
    return failing ? 1 : 0;
}

} // namespace

void add_diff_command(CLI::App& app) {
    auto a = std::make_shared<DiffArgs>();
    CLI::App* cmd = app.add_subcommand(
        "diff", "Compare two EXRs part by part (A against the reference B); exit 1 on drift");
    cmd->add_option("a", a->a, "The new render")->required()->check(CLI::ExistingFile);
    cmd->add_option("b", a->b, "The reference")->required()->check(CLI::ExistingFile);
    cmd->add_option("--part", a->parts, "Compare only this part (repeatable)");
    cmd->add_option("--max-rmse", a->max_rmse, "Fail a part whose RMSE exceeds X")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--max-rel", a->max_rel,
                    "Fail a part whose RMSE exceeds Y times the reference's RMS value")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--heatmap", a->heatmap,
                    "Write a PNG of |A - B| of the first failing part (else the first part)");
    cmd->add_flag("--json", a->json, "Machine-readable report on standard output");
    cmd->final_callback([a] { throw CLI::RuntimeError(run_diff(*a)); });
}

} // namespace umbra::cli
