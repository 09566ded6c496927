#include "core/media/vdb_medium.h"

#include "core/media/empty_space.h"

#include <atomic>
#include <cmath>
#include <mutex>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Statistics.h>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "core/media/blackbody.h"
#include "core/util/bounded_text.h"
#include "core/util/log.h"

namespace umbra {
namespace {

constexpr int kBlockLog2 = 2; // majorant cells: 4^3 voxels, finer than OpenVDB leaf nodes
constexpr uint64_t kMaxMajorantCells = uint64_t(64) << 20; // 512 MB of majorants (two arrays)
// Beyond this many cells over the active bounding box (4 MB of floats), majorants are kept in
// bricks of 16^3 cells that exist only where voxels are: a sparse cloud, or two voxels far
// apart, costs what its occupied bricks cost, and rays skip absent bricks whole. Below it the
// dense grid is small and cache-resident; above it the bricks won on the Disney-size cloud too
// (bench/RESULTS.md: 0.76x the render time, less memory), so the bound is low.
constexpr uint64_t kMaxDenseMajorantCells = uint64_t(1) << 20;
constexpr int kBrickLog2 = 4;
constexpr int kBrick = 1 << kBrickLog2;
constexpr size_t kBrickCells = size_t(kBrick) * kBrick * kBrick;
bool g_force_sparse_majorants = false;
bool g_skip_empty_space = true;
bool g_dense_density = true;
// A grid whose leaves fill a small box is also kept as one dense array of its values over that
// box: a density lookup is then eight loads, with no tree walk and no leaf edges (a third of the
// stencils straddle two or more 8^3 leaves). Up to this many voxels (64 MB), and only when the
// box is at most kDenseVoxelsPerStored times the voxels the leaves store.
constexpr uint64_t kMaxDenseDensityVoxels = uint64_t(16) << 20;
constexpr uint64_t kDenseVoxelsPerStored = 8;
constexpr int kBlock = 1 << kBlockLog2;

void init_openvdb_once() {
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

std::atomic<uint64_t> g_next_serial{1};

} // namespace

struct VdbMedium::Impl {
    openvdb::FloatGrid::Ptr grid;
    uint64_t serial = 0; // unique per loaded grid, for per-thread accessor caches
    float scale = 1;
    Transform index_to_world, world_to_index;
    Bounds3 world_bounds;
    // Majorant grid over leaf-node blocks: for cell c, the maximum density that trilinear
    // interpolation can return anywhere inside it (leaf maxima dilated by one block, since the
    // interpolation stencil reaches one voxel into the neighbours).
    openvdb::Coord block_lo; // block coordinates of cell (0,0,0)
    int dims[3] = {0, 0, 0};
    std::vector<float> cell_max; // dense: dims[0] * dims[1] * dims[2] cells
    float global_max = 0;
    // Sparse (large boxes): bricks of kBrick^3 cells, by brick coordinates.
    bool sparse = false;
    int brick_dims[3] = {0, 0, 0};
    std::unordered_map<uint64_t, uint32_t> brick_index;
    std::vector<float> brick_cells; // kBrickCells per brick, x fastest

    uint64_t brick_key(int bx, int by, int bz) const {
        return (uint64_t(bz) * uint64_t(brick_dims[1]) + uint64_t(by)) * uint64_t(brick_dims[0]) +
               uint64_t(bx);
    }
    // Cell (x, y, z)'s place within its brick (x fastest).
    static size_t in_brick(int x, int y, int z) {
        const int m = kBrick - 1;
        return (size_t(z & m) * kBrick + size_t(y & m)) * kBrick + size_t(x & m);
    }
    // The brick's cells, or null when it holds none.
    const float* brick(int bx, int by, int bz) const {
        const auto it = brick_index.find(brick_key(bx, by, bz));
        return it == brick_index.end() ? nullptr : &brick_cells[size_t(it->second) * kBrickCells];
    }
    // Cell (x, y, z) (0 <= x < dims[0] ...) for writing; creates its brick.
    float& cell_ref(int x, int y, int z) {
        if (!sparse) return cell_max[(size_t(z) * dims[1] + y) * dims[0] + x];
        const auto [it, fresh] =
            brick_index.emplace(brick_key(x >> kBrickLog2, y >> kBrickLog2, z >> kBrickLog2),
                                uint32_t(brick_cells.size() / kBrickCells));
        if (fresh) {
            if ((brick_cells.size() + kBrickCells) > size_t(kMaxMajorantCells))
                throw std::runtime_error(
                    "the voxels occupy more majorant bricks than the limit of " +
                    std::to_string(kMaxMajorantCells * sizeof(float) >> 20) + " MB");
            brick_cells.resize(brick_cells.size() + kBrickCells, 0.0f);
        }
        return brick_cells[size_t(it->second) * kBrickCells + in_brick(x, y, z)];
    }
    bool has_majorants() const { return sparse ? !brick_cells.empty() : !cell_max.empty(); }
    // Minorants beside the majorants, in the same layout (cell_min as cell_max, brick_min as
    // brick_cells): the least density trilinear interpolation can return in the cell. Empty
    // when unknown (velocity blur reads density elsewhere): the minorant is then 0.
    std::vector<float> cell_min, brick_min;
    bool has_minorants() const { return sparse ? !brick_min.empty() : !cell_min.empty(); }
    // Empty-space skipping (empty_space.h), in the same layout again: each cell's chessboard
    // distance to the nearest cell with a positive majorant, within the dense grid or within its
    // own brick (the walk inside a brick never leaves it). Empty: no skipping. One byte a cell.
    std::vector<uint8_t> cell_reach, brick_reach;
    void build_reach();
    // The dense copy of the density grid's values (unscaled, as stored; z fastest), over the
    // index box [dense_lo, dense_lo + dense_dims); empty when the grid is too large or sparse.
    // Stencils that reach outside the box read the tree.
    std::vector<float> dense;
    openvdb::Coord dense_lo;
    int dense_dims[3] = {0, 0, 0};
    // Stencil origins (the least corner of the eight voxels) that lie in the box, per axis:
    // dense_dims - 1, or 0 without a copy, so that no lookup uses it.
    unsigned dense_stencils[3] = {0, 0, 0};
    void build_dense();
    // Cell (x, y, z)'s minorant for writing; null outside the grid or where no brick is.
    float* min_slot(int x, int y, int z) {
        if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) return nullptr;
        if (!sparse) return &cell_min[(size_t(z) * dims[1] + y) * dims[0] + x];
        const auto it =
            brick_index.find(brick_key(x >> kBrickLog2, y >> kBrickLog2, z >> kBrickLog2));
        if (it == brick_index.end()) return nullptr;
        return &brick_min[size_t(it->second) * kBrickCells + in_brick(x, y, z)];
    }

    // Extra grids (VdbExtraGrids), each with its own transform.
    struct Scalar {
        openvdb::FloatGrid::Ptr grid;
        Transform world_to_index;
    };
    struct Vector {
        openvdb::Vec3SGrid::Ptr grid;
        Transform world_to_index;
    };
    std::optional<Scalar> emission, temperature;
    std::optional<Vector> color, velocity;
    VdbExtraGrids extra;
    // Velocity blur: the scene's object -> world map (velocities are in the file's world units)
    // and the longest displacement any lookup can see over the shutter, in density voxels.
    Transform object_to_world;
    float max_shift_voxels = 0;
    bool blurred() const { return velocity.has_value() && max_shift_voxels > 0; }
    // The point whose grids a lookup at p and shutter position `time` reads: p advected back over
    // the sample's time offset from the frame by the velocity found where one step back leads
    // (two semi-Lagrangian steps: the velocity at the time is estimated by advecting it too, as
    // Kim and Ko's Eulerian motion blur and Cycles do; one step, the velocity at p, blurs a
    // wind-blown plume visibly differently: BlenderAnimation.VelocityBlurOfAWindBlownPlume...).
    // Both steps move p by at most the fastest velocity times the offset, which bounds the
    // majorants' reach (measure_velocity).
    Vec3 advected(const Vec3& p, float time) const {
        if (!blurred()) return p;
        const float seconds = extra.shutter.frame_offset(time) / extra.fps;
        if (seconds == 0) return p;
        const Vec3& k = extra.velocity_scale;
        auto step = [&](const Vec3& at) {
            const Vec3 q = velocity->world_to_index.point(at);
            const openvdb::Vec3s v = openvdb::tools::BoxSampler::sample(
                velocity_accessor(), openvdb::Vec3R(q.x, q.y, q.z));
            return p -
                   object_to_world.vector(Vec3(v.x() * k.x, v.y() * k.y, v.z() * k.z)) * seconds;
        };
        return step(step(p));
    }
    void measure_velocity();
    // The calling thread's accessor of the velocity grid, kept between calls (see sigma_t).
    const openvdb::Vec3SGrid::ConstUnsafeAccessor& velocity_accessor() const;
    // Where the medium emits, tracking needs tentative collisions even with no density: the
    // majorant there is at least this (one per majorant cell on average), in world units.
    float emission_floor = 0;

    void build_majorants();
    void build_minorants();
};

namespace {

// A scalar grid of any precision as a float grid: float and half read as float; double is
// converted once. Throws naming the grid's type otherwise.
openvdb::FloatGrid::Ptr as_float_grid(const openvdb::GridBase::Ptr& base, const std::string& path,
                                      const std::string& name) {
    if (auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(base)) return f;
    if (const auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(base)) {
        auto f = openvdb::FloatGrid::create(std::make_shared<openvdb::FloatTree>(d->tree()));
        f->setTransform(d->transform().copy());
        return f;
    }
    throw std::runtime_error(path + ": grid '" + name + "' is of type " + base->valueType() +
                             ", expected a scalar grid (float, half or double)");
}

openvdb::Vec3SGrid::Ptr as_vector_grid(const openvdb::GridBase::Ptr& base, const std::string& path,
                                       const std::string& name) {
    if (auto v = openvdb::gridPtrCast<openvdb::Vec3SGrid>(base)) return v;
    if (const auto d = openvdb::gridPtrCast<openvdb::Vec3DGrid>(base)) {
        auto v = openvdb::Vec3SGrid::create(std::make_shared<openvdb::Vec3STree>(d->tree()));
        v->setTransform(d->transform().copy());
        return v;
    }
    throw std::runtime_error(path + ": grid '" + name + "' is of type " + base->valueType() +
                             ", expected a colour (vec3) grid");
}

// Index -> world of a grid (affine: recovered from the images of the origin and the axes).
Transform index_to_world_of(const openvdb::GridBase& g, const Transform& object_to_world) {
    const openvdb::Vec3d o = g.indexToWorld(openvdb::Vec3d(0, 0, 0));
    Mat4 m;
    for (int a = 0; a < 3; ++a) {
        openvdb::Vec3d e(0, 0, 0);
        e[a] = 1;
        const openvdb::Vec3d w = g.indexToWorld(e) - o;
        for (int r = 0; r < 3; ++r) m(r, a) = static_cast<float>(w[r]);
    }
    for (int r = 0; r < 3; ++r) m(r, 3) = static_cast<float>(o[r]);
    return object_to_world * Transform(m);
}

} // namespace

void VdbMedium::Impl::build_majorants() {
    openvdb::CoordBBox bb = grid->evalActiveVoxelBoundingBox();
    // Emissive grids' voxels, in this grid's index space (their transforms may differ: a
    // simulation's noise pass refines some grids only).
    std::vector<openvdb::Coord> glowing;
    for (const auto* e : {&emission, &temperature}) {
        if (!*e) continue;
        const Transform to_index = world_to_index * (*e)->world_to_index.inverse();
        const openvdb::FloatTree& t = (*e)->grid->tree();
        for (auto v = t.cbeginValueOn(); v; ++v) {
            if (!(*v > 0)) continue;
            openvdb::CoordBBox vb;
            v.getBoundingBox(vb);
            // A tile's corners, a voxel's centre: transformed, they bound its cells.
            for (int i = 0; i < 8; ++i) {
                const Vec3 c(float(i & 1 ? vb.max().x() : vb.min().x()),
                             float(i & 2 ? vb.max().y() : vb.min().y()),
                             float(i & 4 ? vb.max().z() : vb.min().z()));
                const Vec3 q = to_index.point(c);
                const openvdb::Coord k(int(std::floor(q.x)), int(std::floor(q.y)),
                                       int(std::floor(q.z)));
                glowing.push_back(k);
                bb.expand(k);
            }
        }
    }
    if (bb.empty()) return;
    // Velocity blur reads density up to max_shift_voxels away: every cell's majorant covers the
    // cells that far around it, and the grid grows by as much on every side.
    const int shift_cells =
        blurred() ? int(std::ceil(double(max_shift_voxels) / double(kBlock))) : 0;
    if (shift_cells > (1 << 20))
        throw std::runtime_error("the velocity grid moves density further than 2^22 voxels within "
                                 "the shutter (a damaged file or a wrong velocity_scale?)");
    if (shift_cells > 0) bb.expand(shift_cells * kBlock);
    // Coordinates near the int range (a damaged file) would overflow the arithmetic below.
    constexpr int kMaxCoord = 1 << 28;
    for (int a = 0; a < 3; ++a)
        if (bb.min()[a] < -kMaxCoord || bb.max()[a] > kMaxCoord)
            throw std::runtime_error("active voxel coordinates beyond +-2^28 (a damaged file?)");
    // One extra cell on every side: the interpolation stencil reaches one voxel beyond.
    const openvdb::Coord lo(bb.min().x() >> kBlockLog2, bb.min().y() >> kBlockLog2,
                            bb.min().z() >> kBlockLog2);
    const openvdb::Coord hi(bb.max().x() >> kBlockLog2, bb.max().y() >> kBlockLog2,
                            bb.max().z() >> kBlockLog2);
    block_lo = lo - openvdb::Coord(1);
    // Dense over the active bounding box while that is small; bricks where voxels are beyond.
    double cells = 1;
    for (int a = 0; a < 3; ++a) cells *= double(hi[a]) - lo[a] + 3;
    for (int a = 0; a < 3; ++a) dims[a] = hi[a] - lo[a] + 3;
    sparse = g_force_sparse_majorants || cells > double(kMaxDenseMajorantCells);
    // Dilating bricks by many cells would cost every voxel the cells of its reach; until the
    // bricks learn a separable dilation, such a blur is refused rather than left to run.
    if (sparse && blurred() && max_shift_voxels > float(2 * kBlock))
        throw std::runtime_error(
            "velocity blur moves density up to " + std::to_string(int(max_shift_voxels)) +
            " voxels within the shutter over a grid this large (" + std::to_string(int64_t(cells)) +
            " majorant cells); at most 8 voxels are supported there: lower velocity_scale or "
            "the shutter");
    if (sparse)
        for (int a = 0; a < 3; ++a) brick_dims[a] = (dims[a] + kBrick - 1) >> kBrickLog2;
    else
        cell_max.assign(size_t(dims[0]) * dims[1] * dims[2], 0.0f);
    // Raw maxima first (the density grid's values), scaled below.
    auto raw_at = [&](const openvdb::Coord& block) -> float* {
        const openvdb::Coord c = block - block_lo;
        if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= dims[0] || c.y() >= dims[1] ||
            c.z() >= dims[2])
            return nullptr;
        return &cell_ref(c.x(), c.y(), c.z());
    };
    const openvdb::FloatTree& tree = grid->tree();
    // Trilinear interpolation at x reads the voxels floor(x) and floor(x) + 1 on each axis, so a
    // point in cell c (voxels [4c, 4c + 4) along an axis) reads voxels 4c ... 4c + 4: voxel v
    // bounds cells (v - 1) >> 2 ... v >> 2. Every stored voxel counts, active or not.
    // A velocity shift of up to two cells is taken here, voxel by voxel (a voxel's reach grows
    // by the shift, which mostly stays inside its own cell: far tighter for slow smoke); a
    // longer one dilates the dense grid after, cell by cell (bricks refuse it, above).
    const int shift_voxels = blurred() ? int(std::ceil(double(max_shift_voxels))) : 0;
    const bool by_voxel = shift_voxels <= 2 * kBlock;
    const int pad_voxels = by_voxel ? shift_voxels : 0;
    auto raise = [&](const openvdb::Coord& a, const openvdb::Coord& b, float val) {
        const openvdb::Coord lo = a - openvdb::Coord(pad_voxels + 1),
                             hi = b + openvdb::Coord(pad_voxels);
        for (int z = lo.z() >> kBlockLog2; z <= hi.z() >> kBlockLog2; ++z)
            for (int y = lo.y() >> kBlockLog2; y <= hi.y() >> kBlockLog2; ++y)
                for (int x = lo.x() >> kBlockLog2; x <= hi.x() >> kBlockLog2; ++x)
                    if (float* r = raw_at({x, y, z})) *r = std::max(*r, val);
    };
    // Leaf by leaf: each voxel raises the few cells around its leaf in a small local array,
    // and only those go to the (dense or brick) store, which is the costly lookup: 27 per leaf
    // instead of 8 per voxel without a velocity pad. Maxima do not depend on the order.
    std::vector<float> local;
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        const openvdb::Coord o = leaf->origin();
        const int dim = int(openvdb::FloatTree::LeafNodeType::DIM);
        const openvdb::Coord clo((o.x() - pad_voxels - 1) >> kBlockLog2,
                                 (o.y() - pad_voxels - 1) >> kBlockLog2,
                                 (o.z() - pad_voxels - 1) >> kBlockLog2);
        const int n = ((o.x() + dim - 1 + pad_voxels) >> kBlockLog2) - clo.x() + 1;
        local.assign(size_t(n) * n * n, 0.0f);
        bool any = false;
        for (auto v = leaf->cbeginValueAll(); v; ++v) {
            if (!(*v > 0)) continue;
            any = true;
            const openvdb::Coord c = v.getCoord();
            const openvdb::Coord a = c - openvdb::Coord(pad_voxels + 1),
                                 b = c + openvdb::Coord(pad_voxels);
            for (int z = (a.z() >> kBlockLog2) - clo.z(); z <= (b.z() >> kBlockLog2) - clo.z(); ++z)
                for (int y = (a.y() >> kBlockLog2) - clo.y(); y <= (b.y() >> kBlockLog2) - clo.y();
                     ++y)
                    for (int x = (a.x() >> kBlockLog2) - clo.x();
                         x <= (b.x() >> kBlockLog2) - clo.x(); ++x) {
                        float& m = local[(size_t(z) * n + size_t(y)) * n + size_t(x)];
                        m = std::max(m, *v);
                    }
        }
        if (!any) continue;
        for (int z = 0; z < n; ++z)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    const float m = local[(size_t(z) * n + size_t(y)) * n + size_t(x)];
                    if (m > 0)
                        if (float* r = raw_at(clo + openvdb::Coord(x, y, z))) *r = std::max(*r, m);
                }
    }
    // Active tiles of internal nodes cover many cells with one value.
    for (auto it = tree.cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue() || *it <= 0) continue;
        openvdb::CoordBBox tb;
        it.getBoundingBox(tb);
        raise(tb.min(), tb.max(), *it);
    }
    if (!sparse && !by_voxel && shift_cells > 0) {
        // A box dilation, axis by axis: the running maximum over 2 shift_cells + 1 cells by van
        // Herk and Gil-Werman's two passes (prefix and suffix maxima over blocks of the window's
        // width), so its cost does not grow with the radius.
        const int r = shift_cells, width = 2 * r + 1;
        std::vector<float> line, prefix, suffix;
        for (int a = 0; a < 3; ++a) {
            const int b = (a + 1) % 3, c = (a + 2) % 3;
            const size_t stride[3] = {1, size_t(dims[0]), size_t(dims[0]) * dims[1]};
            const size_t n = size_t(dims[a]), m = n + 2 * size_t(r);
            line.assign(m, 0.0f);
            prefix.resize(m);
            suffix.resize(m);
            for (int j = 0; j < dims[b]; ++j)
                for (int k = 0; k < dims[c]; ++k) {
                    float* base = &cell_max[size_t(j) * stride[b] + size_t(k) * stride[c]];
                    // Majorants are >= 0: zeros pad the line's ends.
                    for (size_t i = 0; i < n; ++i) line[i + size_t(r)] = base[i * stride[a]];
                    for (size_t i = 0; i < m; ++i)
                        prefix[i] =
                            i % size_t(width) == 0 ? line[i] : std::max(prefix[i - 1], line[i]);
                    for (size_t i = m; i-- > 0;)
                        suffix[i] = (i + 1) % size_t(width) == 0 || i + 1 == m
                                        ? line[i]
                                        : std::max(suffix[i + 1], line[i]);
                    for (size_t i = 0; i < n; ++i)
                        base[i * stride[a]] = std::max(suffix[i], prefix[i + 2 * size_t(r)]);
                }
        }
    }
    for (float* m : {cell_max.data(), brick_cells.data()}) {
        const size_t n = m == cell_max.data() ? cell_max.size() : brick_cells.size();
        for (size_t i = 0; i < n; ++i) {
            global_max = std::max(global_max, m[i]);
            m[i] *= scale;
        }
    }
    if (!glowing.empty()) {
        // One block is kBlock voxels: a floor of one tentative collision per block, in world
        // units along the grid's x axis.
        const float block = length(index_to_world.vector(Vec3(float(kBlock), 0, 0)));
        emission_floor = 1 / std::max(block, 1e-12f);
        const int g = shift_cells; // glowing voxels move with the velocity too
        for (const openvdb::Coord& k : glowing)
            for (int z = ((k.z() - 1) >> kBlockLog2) - g; z <= ((k.z() + 1) >> kBlockLog2) + g; ++z)
                for (int y = ((k.y() - 1) >> kBlockLog2) - g; y <= ((k.y() + 1) >> kBlockLog2) + g;
                     ++y)
                    for (int x = ((k.x() - 1) >> kBlockLog2) - g;
                         x <= ((k.x() + 1) >> kBlockLog2) + g; ++x) {
                        const openvdb::Coord c = openvdb::Coord(x, y, z) - block_lo;
                        if (c.x() < 0 || c.y() < 0 || c.z() < 0 || c.x() >= dims[0] ||
                            c.y() >= dims[1] || c.z() >= dims[2])
                            continue;
                        float& m = cell_ref(c.x(), c.y(), c.z());
                        m = std::max(m, emission_floor);
                    }
    }
    // World bounds of the majorant grid (conservative: it includes the dilation border).
    for (int i = 0; i < 8; ++i) {
        const Vec3 corner(float((i & 1 ? dims[0] : 0) + block_lo.x()) * kBlock,
                          float((i & 2 ? dims[1] : 0) + block_lo.y()) * kBlock,
                          float((i & 4 ? dims[2] : 0) + block_lo.z()) * kBlock);
        world_bounds.extend(index_to_world.point(corner));
    }
}

void VdbMedium::Impl::build_minorants() {
    // A lookup under velocity blur reads the density somewhere else: no bound from below there.
    if (blurred() || !has_majorants()) return;
    if (sparse)
        brick_min.assign(brick_cells.size(), 0.0f);
    else
        cell_min.assign(cell_max.size(), 0.0f);
    // Each cell's own voxels first. A leaf node (8^3 voxels, aligned) holds exactly 2^3 cells;
    // every stored value counts, active or not, and a cell no leaf or tile covers reads the
    // background, 0 (the initial value).
    using Leaf = openvdb::FloatTree::LeafNodeType;
    static_assert(Leaf::DIM == 2 * kBlock, "a leaf node holds 2^3 majorant cells");
    const openvdb::FloatTree& tree = grid->tree();
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        const openvdb::Coord o = leaf->origin();
        for (int cz = 0; cz < 2; ++cz)
            for (int cy = 0; cy < 2; ++cy)
                for (int cx = 0; cx < 2; ++cx) {
                    float m = kInfinity;
                    for (int z = 0; z < kBlock; ++z)
                        for (int y = 0; y < kBlock; ++y)
                            for (int x = 0; x < kBlock; ++x)
                                m = std::min(
                                    m, leaf->getValue(Leaf::coordToOffset(
                                           o + openvdb::Coord(cx * kBlock + x, cy * kBlock + y,
                                                              cz * kBlock + z))));
                    const openvdb::Coord c =
                        openvdb::Coord(o.x() >> kBlockLog2, o.y() >> kBlockLog2,
                                       o.z() >> kBlockLog2) +
                        openvdb::Coord(cx, cy, cz) - block_lo;
                    if (m > 0)
                        if (float* r = min_slot(c.x(), c.y(), c.z())) *r = m;
                }
    }
    // Active tiles of internal nodes (aligned to leaves, so to cells) cover their cells with
    // one value.
    for (auto it = tree.cbeginValueOn(); it; ++it) {
        if (it.isVoxelValue() || !(*it > 0)) continue;
        openvdb::CoordBBox tb;
        it.getBoundingBox(tb);
        const openvdb::Coord lo = tb.min() >> kBlockLog2, hi = tb.max() >> kBlockLog2;
        for (int z = std::max(lo.z() - block_lo.z(), 0);
             z <= std::min(hi.z() - block_lo.z(), dims[2] - 1); ++z)
            for (int y = std::max(lo.y() - block_lo.y(), 0);
                 y <= std::min(hi.y() - block_lo.y(), dims[1] - 1); ++y)
                for (int x = std::max(lo.x() - block_lo.x(), 0);
                     x <= std::min(hi.x() - block_lo.x(), dims[0] - 1); ++x)
                    if (float* r = min_slot(x, y, z)) *r = *it;
    }
    // Interpolation in cell c reads its own voxels and the first layer of cell c + 1 on each
    // axis (build_majorants): its minorant is the least own minimum over c + {0, 1}^3, taken
    // axis by axis. Each pass runs in increasing order along its axis, so the neighbour it reads
    // is not yet overwritten (bricks in increasing key order, which is z, y, x major: a
    // neighbour brick comes after).
    std::vector<std::pair<uint64_t, uint32_t>> bricks;
    if (sparse) {
        bricks.assign(brick_index.begin(), brick_index.end());
        std::sort(bricks.begin(), bricks.end());
    }
    for (int a = 0; a < 3; ++a) {
        if (!sparse) {
            const size_t stride[3] = {1, size_t(dims[0]), size_t(dims[0]) * dims[1]};
            size_t i = 0;
            for (int z = 0; z < dims[2]; ++z)
                for (int y = 0; y < dims[1]; ++y)
                    for (int x = 0; x < dims[0]; ++x, ++i) {
                        const int at[3] = {x, y, z};
                        const float next = at[a] + 1 < dims[a] ? cell_min[i + stride[a]] : 0.0f;
                        cell_min[i] = std::min(cell_min[i], next);
                    }
            continue;
        }
        const size_t stride[3] = {1, size_t(kBrick), size_t(kBrick) * kBrick};
        for (const auto& [key, slot] : bricks) {
            const int bx = int(key % uint64_t(brick_dims[0]));
            const int by = int(key / uint64_t(brick_dims[0]) % uint64_t(brick_dims[1]));
            const int bz = int(key / (uint64_t(brick_dims[0]) * uint64_t(brick_dims[1])));
            int b[3] = {bx, by, bz};
            float* base = &brick_min[size_t(slot) * kBrickCells];
            ++b[a];
            const float* next_brick = b[a] < brick_dims[a] ? brick(b[0], b[1], b[2]) : nullptr;
            const float* next_base =
                next_brick ? &brick_min[size_t(next_brick - brick_cells.data())] : nullptr;
            size_t i = 0;
            for (int z = 0; z < kBrick; ++z)
                for (int y = 0; y < kBrick; ++y)
                    for (int x = 0; x < kBrick; ++x, ++i) {
                        const int at[3] = {x, y, z};
                        float next = 0;
                        if (at[a] + 1 < kBrick)
                            next = base[i + stride[a]];
                        else if (next_base)
                            next = next_base[i - size_t(kBrick - 1) * stride[a]];
                        base[i] = std::min(base[i], next);
                    }
        }
    }
    for (std::vector<float>* v : {&cell_min, &brick_min})
        for (float& m : *v) m *= scale;
}

void VdbMedium::Impl::build_dense() {
    const openvdb::FloatTree& tree = grid->tree();
    openvdb::CoordBBox box;
    if (!tree.evalLeafBoundingBox(box) || box.empty()) return;
    const uint64_t stored = uint64_t(tree.leafCount()) * openvdb::FloatTree::LeafNodeType::SIZE;
    uint64_t voxels = 1;
    for (int a = 0; a < 3; ++a) voxels *= uint64_t(box.dim()[a]);
    if (voxels > kMaxDenseDensityVoxels || voxels > kDenseVoxelsPerStored * stored) return;
    dense_lo = box.min();
    for (int a = 0; a < 3; ++a) {
        dense_dims[a] = int(box.dim()[a]);
        dense_stencils[a] = unsigned(dense_dims[a] - 1);
    }
    dense.resize(voxels);
    // Every stored value, active or not, and tiles' values: what the tree's lookups return.
    const auto acc = grid->getConstUnsafeAccessor();
    size_t i = 0;
    for (int x = 0; x < dense_dims[0]; ++x)
        for (int y = 0; y < dense_dims[1]; ++y)
            for (int z = 0; z < dense_dims[2]; ++z, ++i)
                dense[i] = acc.getValue(dense_lo.offsetBy(x, y, z));
}

void VdbMedium::Impl::build_reach() {
    if (!has_majorants()) return;
    if (!sparse) {
        cell_reach.resize(cell_max.size());
        chessboard_distance(cell_max.data(), dims, cell_reach.data());
        return;
    }
    brick_reach.resize(brick_cells.size());
    const int n[3] = {kBrick, kBrick, kBrick};
    for (size_t b = 0; b < brick_cells.size(); b += kBrickCells)
        chessboard_distance(&brick_cells[b], n, &brick_reach[b]);
}

VdbMedium::VdbMedium(const std::string& path, const std::string& grid_name, float density_scale,
                     const Transform& object_to_world, const VdbExtraGrids& extra)
    : impl_(std::make_unique<Impl>()) {
    init_openvdb_once();
    openvdb::GridBase::Ptr base;
    std::vector<std::pair<std::string, openvdb::GridBase::Ptr>> more;
    try {
        openvdb::io::File file(path);
        // No delayed loading: the file is read whole, now (and OpenVDB's delayed-load path asserts
        // on a damaged leaf index instead of throwing).
        file.open(false);
        auto read = [&](const std::string& name) {
            if (!file.hasGrid(name)) {
                std::string names;
                for (auto it = file.beginName(); it != file.endName(); ++it)
                    if (names.size() > 512) {
                        names += ", ...";
                        break;
                    } else {
                        names += (names.empty() ? "" : ", ") + *it;
                    }
                // A damaged file's names can be of any length: the list is bounded.
                throw std::runtime_error(
                    path + ": no grid named '" + bound_text(name, 128) +
                    "' (grids: " + (names.empty() ? "none" : bound_text(names, 512)) + ")");
            }
            return file.readGrid(name);
        };
        base = read(grid_name);
        for (const std::string* n :
             {&extra.emission, &extra.temperature, &extra.color, &extra.velocity})
            if (!n->empty()) more.push_back({*n, read(*n)});
        file.close();
    } catch (const openvdb::Exception& e) {
        // OpenVDB can put a garbage length's worth of bytes in its message: bounded.
        throw std::runtime_error(path + ": cannot read OpenVDB file: " + bound_text(e.what()));
    }
    // Float grids, also those stored as half (OpenVDB widens them on read); double grids (some
    // simulation tools and public datasets) are converted once, here.
    impl_->grid = as_float_grid(base, path, grid_name);
    auto check = [&](const openvdb::GridBase& g, const std::string& name) {
        if (!g.transform().isLinear())
            throw std::runtime_error(path + ": grid '" + name + "' has a non-linear transform");
    };
    check(*impl_->grid, grid_name);
    if (impl_->grid->background() != 0.0f)
        throw std::runtime_error(path + ": grid '" + grid_name +
                                 "' has a non-zero background; density must be 0 outside it");
    impl_->scale = density_scale;
    impl_->serial = g_next_serial++;
    impl_->index_to_world = index_to_world_of(*impl_->grid, object_to_world);
    impl_->world_to_index = impl_->index_to_world.inverse();
    impl_->extra = extra;
    for (auto& [name, g] : more) {
        check(*g, name);
        const Transform to_index = index_to_world_of(*g, object_to_world).inverse();
        if (name == extra.velocity) {
            impl_->velocity = Impl::Vector{as_vector_grid(g, path, name), to_index};
        }
        if (name == extra.color) {
            impl_->color = Impl::Vector{as_vector_grid(g, path, name), to_index};
        } else if (name != extra.velocity) {
            auto f = as_float_grid(g, path, name);
            auto& slot = name == extra.emission ? impl_->emission : impl_->temperature;
            slot = Impl::Scalar{f, to_index};
            // A constant -1 grid (mantaflow writes some) or an empty one emits nothing.
            float hi = 0;
            if (f->activeVoxelCount() > 0) hi = openvdb::tools::minMax(f->tree()).max();
            if (f->activeVoxelCount() == 0 || !(hi > 0))
                log_warning(path + ": grid '" + name + "' " +
                            (f->activeVoxelCount() == 0 ? "is empty" : "has no positive value") +
                            ": it emits nothing");
        }
    }
    emissive = impl_->emission.has_value() || impl_->temperature.has_value();
    impl_->object_to_world = object_to_world;
    if (impl_->velocity) impl_->measure_velocity();
    try {
        impl_->build_majorants();
        impl_->build_minorants();
        if (g_skip_empty_space) impl_->build_reach();
        if (g_dense_density) impl_->build_dense();
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(path + ": grid '" + grid_name + "': " + e.what());
    }
    // A grid that cannot scatter or absorb anything is almost always a wrong grid name or scale
    // (mantaflow writes a constant -1 grid, for one): say so rather than render nothing.
    const std::string effect =
        emissive ? "it neither scatters nor absorbs (it still emits)" : "this medium is invisible";
    if (impl_->grid->activeVoxelCount() == 0)
        log_warning(path + ": grid '" + grid_name + "' is empty: " + effect);
    else if (!(impl_->global_max > 0))
        log_warning(path + ": grid '" + grid_name + "' has no positive value: " + effect);
}

VdbMedium::~VdbMedium() = default;

void VdbMedium::Impl::measure_velocity() {
    // The fastest value any interpolation can return is the fastest stored one (trilinear
    // weights are a convex combination), in scene units per second.
    float vmax = 0;
    for (auto v = velocity->grid->tree().cbeginValueAll(); v; ++v) {
        const openvdb::Vec3s x = *v;
        const Vec3& k = extra.velocity_scale;
        const float s = length(object_to_world.vector(Vec3(x.x() * k.x, x.y() * k.y, x.z() * k.z)));
        if (!std::isfinite(s))
            throw std::runtime_error("velocity grid '" + extra.velocity +
                                     "' holds a non-finite value");
        vmax = std::max(vmax, s);
    }
    const float seconds =
        std::max(std::fabs(extra.shutter.open), std::fabs(extra.shutter.close)) / extra.fps;
    const float world = vmax * seconds;
    // Longest image of a unit world vector in density voxels: at most the spectral norm of
    // world -> index's linear part A, bounded by the smaller of its Frobenius norm and the root
    // of the largest absolute row sum of A^T A (Gershgorin). Both bounds are safe; the second is
    // exact for rotations with a uniform scale, the usual grid transform.
    const Mat4& w2i = world_to_index.matrix();
    double ata[3][3] = {};
    double frob = 0;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            frob += double(w2i(r, c)) * w2i(r, c);
            for (int k = 0; k < 3; ++k) ata[r][c] += double(w2i(k, r)) * w2i(k, c);
        }
    double rows = 0;
    for (int r = 0; r < 3; ++r)
        rows = std::max(rows, std::fabs(ata[r][0]) + std::fabs(ata[r][1]) + std::fabs(ata[r][2]));
    const double norm = std::min(std::sqrt(frob), std::sqrt(rows));
    max_shift_voxels = float(world * norm);
}

namespace {

// Amanatides-Woo traversal of the unit cells [lo, hi) crossed by o + t d for t in [t0, t1];
// visit(cell, t_enter, t_exit) for each, in order, until it returns false. reach(cell) is the
// cell's chessboard distance to anything (empty_space.h): from a cell at distance k >= 2 the walk
// leaves the empty cube of the cells within k - 1 in one step, visiting none of them (they are
// empty, so visit would do nothing with them).
template <class Reach, class Visit>
void march_cells(const Vec3& o, const Vec3& d, float t0, float t1, const int lo[3], const int hi[3],
                 Reach&& reach, Visit&& visit) {
    const Vec3 p = o + d * t0;
    int cell[3], step[3];
    float next[3], delta[3];
    for (int a = 0; a < 3; ++a) {
        // Clamping keeps a start point that rounding put just outside in the first cell.
        cell[a] = std::clamp(int(std::floor(p[a])), lo[a], hi[a] - 1);
        if (d[a] > 0) {
            step[a] = 1;
            delta[a] = 1 / d[a];
            next[a] = t0 + (float(cell[a] + 1) - p[a]) / d[a];
        } else if (d[a] < 0) {
            step[a] = -1;
            delta[a] = -1 / d[a];
            next[a] = t0 + (float(cell[a]) - p[a]) / d[a];
        } else {
            step[a] = 0;
            delta[a] = kInfinity;
            next[a] = kInfinity;
        }
    }
    float t = t0;
    while (t < t1) {
        if (const int r = int(reach(cell)) - 1; r > 0) {
            // The cube [cell - r, cell + r] is empty: go to where the ray leaves it.
            int axis = 0;
            float t_exit = kInfinity;
            for (int a = 0; a < 3; ++a) {
                if (step[a] == 0) continue;
                const float face = float(step[a] > 0 ? cell[a] + r + 1 : cell[a] - r);
                const float ta = (face - o[a]) / d[a];
                if (ta < t_exit) t_exit = ta, axis = a;
            }
            if (!(t_exit < t1)) return;
            t = std::max(t, t_exit);
            // The exit axis steps out of the cube; rounding may not move the others out of it.
            int c[3];
            for (int a = 0; a < 3; ++a)
                c[a] = a == axis
                           ? cell[a] + step[a] * (r + 1)
                           : std::clamp(int(std::floor(o[a] + d[a] * t)), cell[a] - r, cell[a] + r);
            for (int a = 0; a < 3; ++a) {
                if (c[a] < lo[a] || c[a] >= hi[a]) return;
                cell[a] = c[a];
                if (step[a] != 0)
                    next[a] =
                        std::max(t, (float(step[a] > 0 ? cell[a] + 1 : cell[a]) - o[a]) / d[a]);
            }
            continue;
        }
        const int axis =
            next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
        const float t_exit = std::min(next[axis], t1);
        if (t_exit > t && !visit(cell, t, t_exit)) return;
        t = t_exit;
        cell[axis] += step[axis];
        next[axis] += delta[axis];
        if (cell[axis] < lo[axis] || cell[axis] >= hi[axis]) break;
    }
}

} // namespace

void VdbMedium::march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const {
    const Impl& im = *impl_;
    if (!im.has_majorants()) return;
    // Work in fine-cell units: p(t) = o + t d with the same t as the world-space ray.
    const Vec3 o = im.world_to_index.point(ray.o) / float(kBlock) -
                   Vec3(float(im.block_lo.x()), float(im.block_lo.y()), float(im.block_lo.z()));
    const Vec3 d = im.world_to_index.vector(ray.d) / float(kBlock);
    Bounds3 grid_box;
    grid_box.lo = Vec3(0.0f);
    grid_box.hi = Vec3(float(im.dims[0]), float(im.dims[1]), float(im.dims[2]));
    float t0 = tmin, t1 = tmax;
    if (!grid_box.intersect({o, d}, t0, t1) || t1 <= t0) return;
    // Contiguous cells with the same bounds are merged into one segment before visiting.
    MajorantSegment pending{0, 0, 0, 0};
    bool go = true;
    auto take = [&](float maj, float mn, float fa, float fb) {
        if (pending.sigma_major > 0 &&
            (pending.t1 != fa || pending.sigma_major != maj || pending.sigma_minor != mn)) {
            go = visitor.visit(pending);
            pending.sigma_major = 0;
            if (!go) return false;
        }
        if (maj > 0) {
            if (pending.sigma_major > 0)
                pending.t1 = fb;
            else
                pending = {fa, fb, maj, mn};
        }
        return true;
    };
    const bool minor = im.has_minorants();
    if (!im.sparse) {
        const int lo[3] = {0, 0, 0};
        auto index = [&](const int* c) {
            return (size_t(c[2]) * im.dims[1] + size_t(c[1])) * im.dims[0] + size_t(c[0]);
        };
        const uint8_t* reach = im.cell_reach.empty() ? nullptr : im.cell_reach.data();
        march_cells(
            o, d, t0, t1, lo, im.dims,
            [&](const int* c) { return reach ? reach[index(c)] : uint8_t(0); },
            [&](const int* c, float fa, float fb) {
                const size_t i = index(c);
                return take(im.cell_max[i], minor ? im.cell_min[i] : 0.0f, fa, fb);
            });
    } else {
        // Bricks first (same t: both scale o and d alike); an absent brick is skipped whole,
        // a present one walked cell by cell.
        const Vec3 ob = o / float(kBrick), db = d / float(kBrick);
        const int blo[3] = {0, 0, 0};
        auto no_reach = [](const int*) { return uint8_t(0); };
        march_cells(
            ob, db, t0, t1, blo, im.brick_dims, no_reach, [&](const int* b, float ba, float bb) {
                const float* cells = im.brick(b[0], b[1], b[2]);
                if (!cells) return true;
                int lo[3], hi[3];
                for (int a = 0; a < 3; ++a) {
                    lo[a] = b[a] << kBrickLog2;
                    hi[a] = std::min(lo[a] + kBrick, im.dims[a]);
                }
                const float* mins =
                    minor ? &im.brick_min[size_t(cells - im.brick_cells.data())] : nullptr;
                const uint8_t* reach = im.brick_reach.empty()
                                           ? nullptr
                                           : &im.brick_reach[size_t(cells - im.brick_cells.data())];
                march_cells(
                    o, d, ba, bb, lo, hi,
                    [&](const int* c) {
                        return reach ? reach[Impl::in_brick(c[0], c[1], c[2])] : uint8_t(0);
                    },
                    [&](const int* c, float fa, float fb) {
                        const size_t i = Impl::in_brick(c[0], c[1], c[2]);
                        return take(cells[i], mins ? mins[i] : 0.0f, fa, fb);
                    });
                return go;
            });
    }
    if (go && pending.sigma_major > 0) visitor.visit(pending);
}

void VdbMedium::force_sparse_majorants(bool on) {
    g_force_sparse_majorants = on;
}

void VdbMedium::skip_empty_space(bool on) {
    g_skip_empty_space = on;
}

void VdbMedium::dense_density(bool on) {
    g_dense_density = on;
}

namespace {
// Density lookups come in runs along a ray, mostly within one leaf node; an accessor that
// survives between calls keeps the leaf cached. One per thread, rebuilt when the thread moves to
// another grid. Keyed by a serial number, not the address, because a later grid may reuse it.
struct CachedAccessor {
    uint64_t serial = 0;
    std::optional<openvdb::FloatGrid::ConstUnsafeAccessor> acc;
};
thread_local CachedAccessor tl_accessor;
struct CachedVectorAccessor {
    uint64_t serial = 0;
    std::optional<openvdb::Vec3SGrid::ConstUnsafeAccessor> acc;
};
thread_local CachedVectorAccessor tl_velocity_accessor;
} // namespace

const openvdb::Vec3SGrid::ConstUnsafeAccessor& VdbMedium::Impl::velocity_accessor() const {
    CachedVectorAccessor& c = tl_velocity_accessor;
    if (c.serial != serial) {
        c.acc.emplace(velocity->grid->getConstUnsafeAccessor());
        c.serial = serial;
    }
    return *c.acc;
}

float VdbMedium::sigma_t(const Vec3& p_now, float time) const {
    const Vec3 q = impl_->world_to_index.point(impl_->advected(p_now, time));
    CachedAccessor& c = tl_accessor;
    if (c.serial != impl_->serial) {
        c.acc.emplace(impl_->grid->getConstUnsafeAccessor());
        c.serial = impl_->serial;
    }
    // Trilinear interpolation (OpenVDB's BoxSampler, written out): from the dense copy when the
    // grid has one and the eight voxels lie in it; otherwise, when they lie in one leaf node, as
    // they do for two thirds of the points, from its buffer directly rather than by eight
    // accessor lookups (a fifth of a dense plume's render time went there).
    using Leaf = openvdb::FloatTree::LeafNodeType;
    const float fx = std::floor(q.x), fy = std::floor(q.y), fz = std::floor(q.z);
    const float tx = q.x - fx, ty = q.y - fy, tz = q.z - fz;
    const openvdb::Coord ijk{int(fx), int(fy), int(fz)};
    float v[8]; // v[dx * 4 + dy * 2 + dz]
    const Impl& im = *impl_;
    const openvdb::Coord r = ijk - im.dense_lo; // unsigned compares: below 0 is above the box
    const Leaf* leaf = nullptr;
    constexpr int kLast = int(Leaf::DIM) - 1;
    if (unsigned(r.x()) < im.dense_stencils[0] && unsigned(r.y()) < im.dense_stencils[1] &&
        unsigned(r.z()) < im.dense_stencils[2]) {
        const size_t sy = size_t(im.dense_dims[2]), sx = sy * size_t(im.dense_dims[1]);
        const float* d = &im.dense[size_t(r.x()) * sx + size_t(r.y()) * sy + size_t(r.z())];
        for (int i = 0; i < 8; ++i)
            v[i] = d[size_t(i >> 2) * sx + size_t(i >> 1 & 1) * sy + (i & 1)];
    } else if ((leaf = c.acc->probeConstLeaf(ijk)) && (ijk.x() & kLast) < kLast &&
               (ijk.y() & kLast) < kLast && (ijk.z() & kLast) < kLast) {
        // A leaf's buffer is x-major: offset = x * DIM^2 + y * DIM + z.
        const float* d = leaf->buffer().data() + Leaf::coordToOffset(ijk);
        constexpr int sx = int(Leaf::DIM * Leaf::DIM), sy = int(Leaf::DIM);
        for (int i = 0; i < 8; ++i) v[i] = d[(i >> 2) * sx + (i >> 1 & 1) * sy + (i & 1)];
    } else {
        for (int i = 0; i < 8; ++i) v[i] = c.acc->getValue(ijk.offsetBy(i >> 2, i >> 1 & 1, i & 1));
    }
    auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
    const float v00 = lerp(v[0], v[1], tz), v01 = lerp(v[2], v[3], tz);
    const float v10 = lerp(v[4], v[5], tz), v11 = lerp(v[6], v[7], tz);
    const float val = lerp(lerp(v00, v01, ty), lerp(v10, v11, ty), tx);
    return std::max(val, 0.0f) * impl_->scale;
}

namespace {
float sample_scalar(const openvdb::FloatGrid& g, const Transform& to_index, const Vec3& p) {
    const Vec3 q = to_index.point(p);
    const auto acc = g.getConstUnsafeAccessor();
    return openvdb::tools::BoxSampler::sample(acc, openvdb::Vec3R(q.x, q.y, q.z));
}
} // namespace

Rgb VdbMedium::albedo_at(const Vec3& p_now, float time) const {
    if (!impl_->color) return albedo;
    const Vec3 p = impl_->advected(p_now, time);
    const Impl::Vector& c = *impl_->color;
    const Vec3 q = c.world_to_index.point(p);
    const auto acc = c.grid->getConstUnsafeAccessor();
    const openvdb::Vec3s v = openvdb::tools::BoxSampler::sample(acc, openvdb::Vec3R(q.x, q.y, q.z));
    Rgb col(v.x(), v.y(), v.z());
    if (impl_->extra.color_premultiplied) {
        const float d = impl_->scale > 0 ? sigma_t(p_now, time) / impl_->scale : 0;
        col = d > 1e-6f ? col / d : Rgb(0.0f);
    }
    return albedo * min(max(col, Rgb(0.0f)), Rgb(1.0f));
}

Rgb VdbMedium::emission_at(const Vec3& p_now, float time) const {
    const Vec3 p = impl_->advected(p_now, time);
    Rgb le(0.0f);
    const VdbExtraGrids& x = impl_->extra;
    if (impl_->emission) {
        const float v = sample_scalar(*impl_->emission->grid, impl_->emission->world_to_index, p);
        if (v > 0) le += x.emission_scale * v;
    }
    if (impl_->temperature) {
        const float v =
            sample_scalar(*impl_->temperature->grid, impl_->temperature->world_to_index, p);
        if (v > 0) {
            const float kelvin = x.temperature_scale * v + x.temperature_offset;
            if (kelvin > 0)
                le += x.blackbody_tint * blackbody_rgb(kelvin) *
                      blackbody_radiance_scale(kelvin, x.blackbody_intensity);
        }
    }
    return le;
}

Bounds3 VdbMedium::world_bounds() const {
    return impl_->world_bounds;
}
size_t VdbMedium::active_voxels() const {
    return impl_->grid->activeVoxelCount();
}
float VdbMedium::max_density() const {
    return impl_->global_max;
}
size_t VdbMedium::memory_bytes() const {
    return impl_->grid->memUsage() +
           (impl_->cell_max.size() + impl_->brick_cells.size() + impl_->cell_min.size() +
            impl_->brick_min.size()) *
               sizeof(float) +
           impl_->cell_reach.size() + impl_->brick_reach.size() +
           impl_->dense.size() * sizeof(float) + impl_->brick_index.size() * 32;
}

} // namespace umbra
