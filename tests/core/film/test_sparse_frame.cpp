// The sparse path (docs/architecture.md): a frame's layers are never made dense. Its means are
// bit for bit the dense path's, the EXR written from it holds exactly the dense image's values
// (layers, shadow ratios, AOVs), and a layer that is empty costs a copy of one compressed block
// per chunk, not a compression of zeros.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <random>

#include "core/io/exr_io.h"
#include "core/render/frame_output.h"
#include "core/job/frame_assembly.h"
#include "core/render/render_tile.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

const char* kThreeCasters = R"({
  "render": {"resolution": [40, 24], "spp": 8, "max_depth": 4},
  "camera": {"eye": [0, 3, 7], "target": [0, 0.5, 0]},
  "lights": [{"type": "point", "position": [1, 5, 2], "intensity": 40}],
  "objects": [
    {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
     "transform": [{"scale": 6}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
    {"name": "a", "shape": {"type": "sphere"}, "material": {"type": "diffuse"},
     "transform": [{"scale": 0.6}, {"translate": [-1.2, 0.6, 0]}]},
    {"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse"},
     "transform": [{"scale": 0.5}, {"translate": [0.3, 0.5, 0.4]}]},
    {"name": "fog", "medium": {"type": "homogeneous", "density": 1.2, "albedo": 0.75},
     "transform": [{"scale": 0.6}, {"translate": [1.4, 0.9, -0.5]}]}],
  "shadow_layers": {"casters": ["a", "b", "fog"], "aovs": ["shadow_ratio", "scattered"]}})";

// Tiles of 8 pixels, each split into three sample ranges, merged in a shuffled order: several
// chunks per pixel, arriving out of order, as on the farm.
FrameBuffer render_split(const Scene& scene) {
    std::vector<TileTask> tasks;
    for (const TileTask& t :
         make_tile_tasks(1, 0, 0, scene.camera.width, scene.camera.height, 8, scene.settings.spp))
        for (auto [b, e] : {std::pair{0, 3}, {3, 5}, {5, 8}}) {
            TileTask s = t;
            s.sample_begin = b, s.sample_end = e;
            tasks.push_back(s);
        }
    std::shuffle(tasks.begin(), tasks.end(), std::mt19937(7));
    FrameBuffer fb = make_frame_buffer(scene);
    for (const TileTask& t : tasks) fb.merge(render_tile(scene, t));
    return fb;
}

TEST(SparseFrame, ResolvesBitForBitAsTheDensePathAndWritesItsValues) {
    const auto scene = scene_from_json(kThreeCasters);
    ASSERT_EQ(scene->layer_layout.num_layers(), 7);
    const FrameBuffer fb = render_split(*scene);
    const std::vector<std::string> names = frame_channel_names(*scene);
    const Image dense = fb.resolve(names);
    const ResolvedFrame sparse = fb.resolve_sparse(names);
    const Image again = sparse.dense(names);
    ASSERT_EQ(dense.data.size(), again.data.size());
    EXPECT_EQ(std::memcmp(dense.data.data(), again.data.data(), dense.data.size() * sizeof(float)),
              0)
        << "the sparse means are not the dense ones, bit for bit";
    size_t entries = 0, nonzero_pixels = 0;
    for (int i = 1; i <= 7; ++i) {
        entries += sparse.layer_entries(i);
        for (int p = 0; p < dense.width * dense.height; ++p) {
            const float* v = &dense.data[size_t(p) * dense.channels() + LayerLayout::channel(i)];
            nonzero_pixels += v[0] != 0 || v[1] != 0 || v[2] != 0;
        }
    }
    EXPECT_GE(entries, nonzero_pixels);
    EXPECT_LT(entries, size_t(7 * dense.width * dense.height)) << "the layers are not sparse";
    // Pruning decides on the same means.
    EXPECT_EQ(surviving_layers(*scene, sparse),
              surviving_layers(*scene, ResolvedFrame::from_dense(dense, 7)));

    // The file holds the dense image's values: every layer, ratio and AOV part.
    const std::string dir = make_temp_dir("sparse_frame");
    write_assembled_frame(dir + "/f.exr", *scene, fb, 1.0, {});
    const std::vector<ExrPartData> parts = read_exr(dir + "/f.exr");
    const std::vector<std::string> layer_names = layer_part_names(*scene);
    const int w = dense.width, h = dense.height;
    auto part = [&](const std::string& name) -> const ExrPartData& {
        for (const ExrPartData& p : parts)
            if (p.name == name) return p;
        throw std::runtime_error("no part " + name);
    };
    // OpenEXR sorts a part's channels by name: B, G, R (and A, B, G, R for the main image).
    const int bgr[3] = {2, 1, 0};
    const ExrPartData& main = part("rgba");
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) ASSERT_EQ(main.image.at(x, y, 3 - c), dense.at(x, y, c));
    for (int i = 1; i <= 7; ++i) {
        const ExrPartData& layer = part(layer_names[size_t(i - 1)]);
        const ExrPartData& ratio = part("ratio" + layer_names[size_t(i - 1)].substr(6));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c) {
                    const float S = dense.at(x, y, LayerLayout::channel(i) + c);
                    const double I = dense.at(x, y, c);
                    ASSERT_EQ(layer.image.at(x, y, bgr[c]), S) << layer.name;
                    ASSERT_EQ(ratio.image.at(x, y, bgr[c]), I + S > 0 ? float(I / (I + S)) : 1.0f)
                        << ratio.name;
                }
    }
    // Each part's umbra/mean (what `umbra info` lists without reading pixels) is its pixels' mean.
    for (const ExrPartData& p : parts) {
        double sum = 0;
        int used = 0;
        for (int c = 0; c < p.image.channels(); ++c) {
            const std::string& n = p.image.channel_names[size_t(c)];
            if (p.image.channels() > 1 && n.back() == 'A') continue;
            ++used;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) sum += p.image.at(x, y, c);
        }
        const double want = sum / double(used * w * h);
        EXPECT_NEAR(std::stod(p.attributes.at("umbra/mean")), want, 1e-9 + 1e-6 * std::abs(want))
            << p.name;
    }
    const ExrPartData& scattered = part("scattered");
    const int sc = scene->layer_layout.scattered_all_channel();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                ASSERT_EQ(scattered.image.at(x, y, bgr[c]), dense.at(x, y, sc + c));
}

TEST(SparseFrame, AnEmptyLayerCostsACopiedBlockPerChunk) {
    std::string objects, casters;
    for (int i = 0; i < 10; ++i) {
        objects += std::string(i ? "," : "") + R"({"name": "p)" + std::to_string(i) +
                   R"(", "shape": {"type": "box"}, "material": {"type": "diffuse"}})";
        casters += std::string(i ? "," : "") + "\"p" + std::to_string(i) + "\"";
    }
    const auto scene = scene_from_json(R"({"render": {"resolution": [128, 64]},
        "camera": {"eye": [0, 0, 5], "target": [0, 0, 0]},
        "lights": [{"type": "point", "position": [0, 3, 0], "intensity": 1}],
        "objects": [)" + objects + R"(], "shadow_layers": {"casters": [)" +
                                       casters + "]}}");
    ASSERT_EQ(scene->layer_layout.num_layers(), 1023);
    // A frame whose main image is noise and whose only non-empty layer is layer 5, in rows
    // 40..41 (one ZIP chunk of 16 rows).
    ResolvedFrame f;
    f.width = 128, f.height = 64, f.num_layers = 1023;
    f.base.width = 128, f.base.height = 64, f.base.channel_names = {"R", "G", "B", "A"};
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    for (int i = 0; i < 128 * 64 * 4; ++i) f.base.data.push_back(u(rng));
    for (int i = 1; i <= 1023; ++i) {
        if (i == 5)
            for (uint32_t p = 40 * 128; p < 42 * 128; ++p) {
                f.pixel.push_back(p);
                for (int c = 0; c < 3; ++c) f.rgb.push_back(0.25f * float(c + 1));
            }
        f.layer_begin.push_back(f.pixel.size());
    }
    const std::string dir = make_temp_dir("sparse_empty");
    const ExrWriteStats stats = write_frame_exr(dir + "/f.exr", *scene, f, {});
    const uint64_t chunks = 64 / 16;
    // Compressed: the main image's chunks, layer 5's one non-empty chunk, and one empty chunk;
    // every other chunk of every layer is a copy of that one.
    EXPECT_EQ(stats.chunks_encoded, chunks + 1 + 1);
    EXPECT_EQ(stats.chunks_copied, 1023 * chunks - 2);
    // The file: the main image's noise, then small blocks (header and offsets included).
    const auto bytes = std::filesystem::file_size(dir + "/f.exr");
    EXPECT_LT(bytes, 128u * 64 * 4 * 4 + 1023 * (chunks * 100 + 2048)) << bytes << " bytes";
    // And it reads back right: layer 5 where it was set, zeros elsewhere and in other layers.
    const std::vector<ExrPartData> parts = read_exr(dir + "/f.exr");
    ASSERT_EQ(parts.size(), 1024u);
    const Image& l5 = parts[5].image;
    EXPECT_EQ(l5.at(10, 40, 2), 0.25f); // R
    EXPECT_EQ(l5.at(10, 41, 0), 0.75f); // B
    EXPECT_EQ(l5.at(10, 42, 2), 0.0f);
    EXPECT_EQ(parts[6].image.at(10, 40, 2), 0.0f);
    int bad = 0, first_bad = -1;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 128; ++x)
            for (int c = 0; c < 4; ++c)
                if (parts[0].image.at(x, y, 3 - c) != f.base.at(x, y, c)) {
                    if (first_bad < 0) first_bad = y * 1000 + x * 10 + c;
                    ++bad;
                }
    EXPECT_EQ(bad, 0) << "first at " << first_bad;
}

} // namespace
} // namespace umbra::test
