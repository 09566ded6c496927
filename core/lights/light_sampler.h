#pragma once
// Which light a shading point samples. Uniform choice wastes most samples of a scene with many
// lights of different powers on the weak or distant ones; this picks lights in proportion to
// an estimate of what they bring to the point: a binary tree over the finite lights (point,
// spot, area), each node holding its lights' bounds and power, walked from the root by the
// nodes' importance, power over squared distance (Conty Estevez and Kulla's light tree,
// without its orientation cones). Distant lights (sun, environments) are picked uniformly
// beside the tree, as pbrt-v4's BVH light sampler does. Every light that can bring anything
// keeps a non-zero probability, and pmf() gives the probability sample() used, for MIS.
#include <cstdint>
#include <vector>

#include "core/lights/light.h"

namespace umbra {

enum class LightSelection {
    Auto,    // All up to kEveryLightUpTo lights, Tree from kTreeFromLights finite lights on,
             // else Power (default)
    Tree,    // by importance at the point
    Power,   // by power alone, the same everywhere
    Uniform, // each light alike (the strategy before the tree, kept for comparisons)
    All,     // no choice: every light at every vertex, each with probability 1
};

// Sampling every light costs a shadow ray per light and removes the choice's noise, which for a
// sun and sky over dense smoke is a third of the variance (bench/RESULTS.md, "Dense plume under
// sun and sky"). With a few lights that is the better trade: the selection's variance grows
// with the number of lights as fast as the cost of taking them all.
constexpr size_t kEveryLightUpTo = 4;

// With few lights, the tree's distance term costs more than it brings: close to an emissive
// caster, say, it gives the caster's own light the samples the key light's shadow (the caster's
// layer) needs. Measured in bench/RESULTS.md ("Light selection").
constexpr size_t kTreeFromLights = 16;

class LightSampler {
public:
    LightSampler() = default;
    // `scene_bounds` sizes the distant lights' power in Power mode.
    LightSampler(const std::vector<Light>& lights, const Bounds3& scene_bounds,
                 LightSelection mode);
    // True in All mode: callers sample each light in turn (sample() then returns -1).
    bool every_light() const { return mode_ == LightSelection::All; }
    // The chosen light's index and its probability; -1 when no light can be chosen.
    int sample(const Vec3& p, float u, float* pmf) const;
    // The probability with which sample() picks `light` at p (1 for every light in All mode).
    float pmf(const Vec3& p, int light) const;

private:
    struct Node {
        Bounds3 bounds;
        float power = 0;
        int first = -1; // leaf: the light's index; inner: -1
        int right = -1; // inner: the right child (the left one follows the node)
    };
    float importance(const Node& node, const Vec3& p) const;
    // The probability of going left at an inner node whose children are `left` and `right`.
    float left_probability(const Node& left, const Node& right, const Vec3& p) const;
    int build(std::vector<int>& order, size_t begin, size_t end, const std::vector<Bounds3>& bounds,
              const std::vector<float>& power, uint64_t path, int depth);

    LightSelection mode_ = LightSelection::Uniform;
    size_t count_ = 0;
    std::vector<Node> nodes_;
    std::vector<int> distant_; // lights beside the tree
    // Per light: the tree's left/right choices from the root (bit i at depth i), and the depth;
    // depth -1 for distant lights.
    std::vector<uint64_t> path_;
    std::vector<int> depth_;
    Distribution1D by_power_; // Power mode
};

// An estimate of a light's emitted power (the mean over the colour channels), for selection
// only: any positive value keeps the estimator unbiased. Distant lights are sized by the
// scene's bounding sphere.
float light_power(const Light& light, const Bounds3& scene_bounds);

} // namespace umbra
