#include "cli/info_command.h"

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/io/exr_io.h"

namespace umbra::cli {
namespace {

struct InfoArgs {
    std::string file;
    bool json = false;
};

// Mean over pixels of the mean of the R, G, B channels (by name suffix), or of all channels when
// the part has no colour channels.
double part_energy(const ExrPartData& p) {
    std::vector<int> rgb;
    for (int c = 0; c < p.image.channels(); ++c) {
        const std::string& n = p.image.channel_names[c];
        const char last = n.empty() ? 0 : n.back();
        const bool colour = (last == 'R' || last == 'G' || last == 'B') &&
                            (n.size() == 1 || n[n.size() - 2] == '.');
        if (colour) rgb.push_back(c);
    }
    if (rgb.empty())
        for (int c = 0; c < p.image.channels(); ++c) rgb.push_back(c);
    const size_t px = size_t(p.image.width) * p.image.height;
    if (px == 0 || rgb.empty()) return 0;
    double s = 0;
    for (size_t i = 0; i < px; ++i)
        for (int c : rgb) s += p.image.data[i * p.image.channels() + c];
    return s / double(px * rgb.size());
}

// A part's header and mean: the writer's `umbra/mean` when the file has it, else computed from
// its pixels (one part in memory at a time: a 1023-layer 1080p frame never is).
struct PartInfo {
    ExrPartHeader header;
    double mean = 0;
};

std::vector<PartInfo> read_part_infos(const std::string& path) {
    const ExrFile file(path);
    std::vector<PartInfo> out;
    for (int i = 0; i < file.parts(); ++i) {
        PartInfo p{file.header(i), 0};
        const auto it = p.header.attributes.find("umbra/mean");
        char* end = nullptr;
        const double m =
            it == p.header.attributes.end() ? 0 : std::strtod(it->second.c_str(), &end);
        if (it != p.header.attributes.end() && end && *end == 0 && !it->second.empty())
            p.mean = m;
        else
            p.mean = part_energy(file.read(i));
        out.push_back(std::move(p));
    }
    return out;
}

int run_info(const InfoArgs& a) {
    std::vector<PartInfo> parts;
    try {
        parts = read_part_infos(a.file);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra: error: %s\n", e.what());
        return 2;
    }
    const double main_energy = parts.empty() ? 0 : parts[0].mean;
    if (a.json) {
        nlohmann::json j;
        j["file"] = a.file;
        j["parts"] = nlohmann::json::array();
        for (const auto& [p, mean] : parts) {
            nlohmann::json pj;
            pj["name"] = p.name;
            pj["width"] = p.width;
            pj["height"] = p.height;
            pj["channels"] = p.channel_names;
            const auto it = p.attributes.find("umbra/casters");
            pj["casters"] = it == p.attributes.end() ? "" : it->second;
            pj["mean"] = mean;
            pj["attributes"] = p.attributes;
            j["parts"].push_back(pj);
        }
        std::printf("%s\n", j.dump(2).c_str());
        return 0;
    }
    std::printf("%s: %zu part(s)", a.file.c_str(), parts.size());
    if (!parts.empty()) std::printf(", %dx%d", parts[0].header.width, parts[0].header.height);
    std::printf("\n");
    if (!parts.empty())
        for (const auto& [k, v] : parts[0].header.attributes)
            if (k != "umbra/casters" && k != "umbra/mean")
                std::printf("  %-36s %s\n", k.c_str(), v.c_str());
    std::printf("  %-4s %-28s %-28s %12s %10s\n", "part", "name", "casters", "mean", "of main");
    for (size_t i = 0; i < parts.size(); ++i) {
        const auto& attrs = parts[i].header.attributes;
        const auto it = attrs.find("umbra/casters");
        const std::string casters = it == attrs.end() ? "?" : it->second;
        const double e = parts[i].mean;
        std::printf("  %-4zu %-28s %-28s %12.6g %9.2f%%\n", i, parts[i].header.name.c_str(),
                    casters.empty() ? "(main image)" : casters.c_str(), e,
                    main_energy > 0 ? 100.0 * e / main_energy : 0.0);
    }
    return 0;
}

} // namespace

void add_info_command(CLI::App& app) {
    auto args = std::make_shared<InfoArgs>();
    CLI::App* cmd =
        app.add_subcommand("info", "List the parts, caster sets, energy and metadata of an EXR");
    cmd->add_option("file", args->file, "EXR file")->required();
    cmd->add_flag("--json", args->json, "Machine-readable output");
    cmd->final_callback([args] { throw CLI::RuntimeError(run_info(*args)); });
}

} // namespace umbra::cli
