// Makes the pictures of docs/compositing.md from a layered render: the edits a compositor does
// with shadow layers (paper Figs. 1, 3, 5, 9), as plain per-pixel arithmetic on the EXR parts.
//   composite_examples FRAME.exr LAYER OUT_DIR
// writes OUT_DIR/{main,layer,removed,faded,recoloured,ratio}.png
#include <cstdio>
#include <string>

#include "core/io/exr_io.h"
#include "core/io/png_io.h"
#include "core/math/vec3.h"

using namespace umbra;

namespace {

const ExrPartData* find(const std::vector<ExrPartData>& parts, const std::string& name) {
    for (const auto& p : parts)
        if (p.name == name) return &p;
    return nullptr;
}

// RGB of a part at a pixel; OpenEXR stores channels sorted, so B, G, R (then A for rgba).
Rgb rgb(const ExrPartData& p, int x, int y) {
    const int n = p.image.channels();
    int r = -1, g = -1, b = -1;
    for (int c = 0; c < n; ++c) {
        const std::string& s = p.image.channel_names[c];
        const char last = s.back();
        if (last == 'R') r = c;
        if (last == 'G') g = c;
        if (last == 'B') b = c;
    }
    return {p.image.at(x, y, r), p.image.at(x, y, g), p.image.at(x, y, b)};
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: composite_examples FRAME.exr LAYER OUT_DIR\n");
        return 2;
    }
    try {
        const auto parts = read_exr(argv[1]);
        const std::string layer = argv[2], out = argv[3];
        const ExrPartData* I = find(parts, "rgba");
        const ExrPartData* S = find(parts, "shadow_" + layer);
        const ExrPartData* ratio = find(parts, "ratio_" + layer);
        if (!I || !S) {
            std::fprintf(stderr, "%s: needs parts rgba and shadow_%s\n", argv[1], layer.c_str());
            return 2;
        }
        const int w = I->image.width, h = I->image.height;
        const char* names[] = {"main", "layer", "removed", "faded", "recoloured", "ratio"};
        for (int k = 0; k < 6; ++k) {
            if (k == 5 && !ratio) continue;
            Image img;
            img.width = w, img.height = h;
            img.channel_names = {"R", "G", "B"};
            img.data.resize(size_t(w) * h * 3);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const Rgb i = rgb(*I, x, y), s = rgb(*S, x, y);
                    Rgb v;
                    switch (k) {
                    case 0:
                        v = i;
                        break; // I
                    case 1:
                        v = s;
                        break; // S
                    case 2:
                        v = i + s;
                        break; // shadow removed
                    case 3:
                        v = i + s * 0.6f;
                        break; // shadow faded to 40 %
                    case 4:
                        v = i + s - s * Rgb(0.25f, 0.45f, 1.0f);
                        break; // shadow tinted blue
                    case 5:
                        v = rgb(*ratio, x, y);
                        break; // I / (I + S)
                    }
                    img.data[(size_t(y) * w + x) * 3] = v.x;
                    img.data[(size_t(y) * w + x) * 3 + 1] = v.y;
                    img.data[(size_t(y) * w + x) * 3 + 2] = v.z;
                }
            write_png_preview(out + "/" + names[k] + ".png", img);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "composite_examples: %s\n", e.what());
        return 1;
    }
    return 0;
}
