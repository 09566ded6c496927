#include "core/lights/light_sampler.h"

#include <algorithm>
#include <cmath>

namespace umbra {

float light_power(const Light& light, const Bounds3& scene_bounds) {
    const Vec3 extent = scene_bounds.empty() ? Vec3(1.0f) : scene_bounds.hi - scene_bounds.lo;
    const float r = std::max(0.5f * length(extent), 1e-3f);
    switch (light.type) {
    case LightType::Point:
        return 4 * kPi * mean(light.intensity);
    case LightType::Spot:
        // The cone's solid angle at full intensity (the falloff counted halfway).
        return 2 * kPi * (1 - 0.5f * (light.cos_inner + light.cos_outer)) * mean(light.intensity);
    case LightType::Area:
        return kPi * mean(light.emission) * light.area * (light.two_sided ? 2.0f : 1.0f);
    case LightType::Directional:
        return kPi * r * r * mean(light.intensity);
    case LightType::ConstantEnvironment:
    case LightType::ImageEnvironment:
        return 4 * kPi * kPi * r * r * mean(light.radiance);
    }
    return 0;
}

namespace {

Bounds3 light_bounds(const Light& light) {
    Bounds3 b;
    if (light.type == LightType::Area) {
        // A moving emitter's bounds hold it at every motion step (its importance is an
        // estimate: any positive value keeps the estimator unbiased).
        for (const Vec3& q : light.mesh->positions) b.extend(q);
        for (const std::vector<Vec3>& step : light.mesh->step_positions)
            for (const Vec3& q : step) b.extend(q);
        if (light.motion && light.motion->moves())
            for (const Mat4& m : light.motion->steps)
                for (const Vec3& q : light.mesh->positions) b.extend(Motion::point(m, q));
    } else {
        b.extend(light.position);
        for (const Vec3& q : light.motion_position) b.extend(q);
    }
    return b;
}

Bounds3 unite(const Bounds3& a, const Bounds3& b) {
    Bounds3 u = a;
    if (!b.empty()) u.extend(b.lo), u.extend(b.hi);
    return u;
}

} // namespace

LightSampler::LightSampler(const std::vector<Light>& lights, const Bounds3& scene_bounds,
                           LightSelection mode)
    : mode_(mode), count_(lights.size()) {
    if (mode_ == LightSelection::Auto) {
        size_t finite = 0;
        for (const Light& l : lights)
            finite += l.type != LightType::Directional && !l.is_environment();
        mode_ = lights.size() <= kEveryLightUpTo ? LightSelection::All
                : finite >= kTreeFromLights      ? LightSelection::Tree
                                                 : LightSelection::Power;
    }
    mode = mode_;
    path_.assign(lights.size(), 0);
    depth_.assign(lights.size(), -2);
    if (mode == LightSelection::Uniform || mode == LightSelection::All) return;
    std::vector<float> power(lights.size());
    float strongest = 0;
    for (size_t i = 0; i < lights.size(); ++i) {
        const float phi = light_power(lights[i], scene_bounds);
        power[i] = std::isfinite(phi) && phi > 0 ? phi : 0.0f;
        strongest = std::max(strongest, power[i]);
    }
    // The estimate can say 0 for a light that emits (a spot whose cone the estimate rounds
    // away): every light keeps a sliver of probability.
    const float sliver = strongest > 0 ? strongest * 1e-6f : 1.0f;
    for (float& x : power) x = std::max(x, sliver);
    if (mode == LightSelection::Power) {
        by_power_ = Distribution1D(power);
        return;
    }
    std::vector<int> finite;
    for (size_t i = 0; i < lights.size(); ++i) {
        if (lights[i].type == LightType::Directional || lights[i].is_environment()) {
            depth_[i] = -1;
            distant_.push_back(int(i));
        } else {
            finite.push_back(int(i));
        }
    }
    if (!finite.empty()) {
        // Each light's bounds once: an area light's are its whole mesh's.
        std::vector<Bounds3> bounds(lights.size());
        for (int i : finite) bounds[size_t(i)] = light_bounds(lights[size_t(i)]);
        nodes_.reserve(2 * finite.size());
        build(finite, 0, finite.size(), bounds, power, 0, 0);
    }
}

int LightSampler::build(std::vector<int>& order, size_t begin, size_t end,
                        const std::vector<Bounds3>& bounds, const std::vector<float>& power,
                        uint64_t path, int depth) {
    const int index = int(nodes_.size());
    nodes_.emplace_back();
    if (end - begin == 1) {
        // One light per leaf. The median split below halves the lights at every level, so the
        // depth (and the path's bits) stays under log2 of their count + 1.
        Node& leaf = nodes_[size_t(index)];
        const int l = order[begin];
        leaf.first = l;
        leaf.bounds = bounds[size_t(l)];
        leaf.power = power[size_t(l)];
        path_[size_t(l)] = path;
        depth_[size_t(l)] = depth;
        return index;
    }
    // Median split of the lights' centres along the widest axis of the centres' bounds.
    Bounds3 centres;
    for (size_t i = begin; i < end; ++i) {
        const Bounds3& b = bounds[size_t(order[i])];
        centres.extend((b.lo + b.hi) * 0.5f);
    }
    const Vec3 e = centres.hi - centres.lo;
    const int axis = e.x >= e.y && e.x >= e.z ? 0 : (e.y >= e.z ? 1 : 2);
    const size_t mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + long(begin), order.begin() + long(mid),
                     order.begin() + long(end), [&](int a, int b) {
                         const Bounds3 &ba = bounds[size_t(a)], &bb = bounds[size_t(b)];
                         const float ca = ba.lo[axis] + ba.hi[axis], cb = bb.lo[axis] + bb.hi[axis];
                         return ca != cb ? ca < cb : a < b;
                     });
    const int left = build(order, begin, mid, bounds, power, path, depth + 1);
    const int right =
        build(order, mid, end, bounds, power, path | (uint64_t(1) << depth), depth + 1);
    Node& node = nodes_[size_t(index)];
    node.right = right;
    node.bounds = unite(nodes_[size_t(left)].bounds, nodes_[size_t(right)].bounds);
    node.power = nodes_[size_t(left)].power + nodes_[size_t(right)].power;
    return index;
}

float LightSampler::importance(const Node& node, const Vec3& p) const {
    // Power over the squared distance to the node's centre, the distance held at least half
    // the node's diagonal: a point inside or next to a cluster does not rank it by how close it
    // happens to be to its centre.
    const Vec3 centre = (node.bounds.lo + node.bounds.hi) * 0.5f;
    const Vec3 half = (node.bounds.hi - node.bounds.lo) * 0.5f;
    const Vec3 d = centre - p;
    const float d2 = std::max(dot(d, d), std::max(dot(half, half), 1e-12f));
    return node.power / d2;
}

float LightSampler::left_probability(const Node& left, const Node& right, const Vec3& p) const {
    const float il = importance(left, p), ir = importance(right, p);
    const float by_power = left.power / (left.power + right.power);
    if (!(il + ir > 0)) return by_power;
    // Defensive: a share of every choice by power alone, so that what distance alone ranks low
    // (a strong light behind a weak one nearby; the light a caster's shadow holds back) keeps
    // its samples.
    return 0.5f * (il / (il + ir)) + 0.5f * by_power;
}

int LightSampler::sample(const Vec3& p, float u, float* pmf) const {
    *pmf = 0;
    if (count_ == 0 || mode_ == LightSelection::All) return -1;
    if (mode_ == LightSelection::Uniform) {
        *pmf = 1.0f / float(count_);
        return int(std::min(size_t(u * float(count_)), count_ - 1));
    }
    if (mode_ == LightSelection::Power) return int(by_power_.sample_discrete(u, pmf));
    // Tree mode: the distant lights and the tree share the choice evenly, as one entry each.
    const size_t entries = distant_.size() + (nodes_.empty() ? 0 : 1);
    if (entries == 0) return -1;
    const float p_distant = float(distant_.size()) / float(entries);
    if (u < p_distant) {
        const size_t i =
            std::min(size_t(u / p_distant * float(distant_.size())), distant_.size() - 1);
        *pmf = 1.0f / float(entries);
        return distant_[i];
    }
    u = std::min((u - p_distant) / (1 - p_distant), 0x1.fffffep-1f);
    float prob = 1 - p_distant;
    size_t n = 0;
    while (nodes_[n].first < 0) {
        const size_t left = n + 1, right = size_t(nodes_[n].right);
        const float pl = left_probability(nodes_[left], nodes_[right], p);
        if (!(pl >= 0)) return -1;
        if (u < pl) {
            u = std::min(u / pl, 0x1.fffffep-1f);
            prob *= pl;
            n = left;
        } else {
            u = std::min((u - pl) / (1 - pl), 0x1.fffffep-1f);
            prob *= 1 - pl;
            n = right;
        }
    }
    *pmf = prob;
    return nodes_[n].first;
}

float LightSampler::pmf(const Vec3& p, int light) const {
    if (light < 0 || size_t(light) >= count_) return 0;
    if (mode_ == LightSelection::All) return 1;
    if (mode_ == LightSelection::Uniform) return 1.0f / float(count_);
    if (mode_ == LightSelection::Power) return by_power_.pmf(size_t(light));
    const int depth = depth_[size_t(light)];
    const size_t entries = distant_.size() + (nodes_.empty() ? 0 : 1);
    if (depth == -1) return 1.0f / float(entries);
    if (depth < 0) return 0;
    float prob = 1 - float(distant_.size()) / float(entries);
    size_t n = 0;
    for (int level = 0; level < depth; ++level) {
        const size_t left = n + 1, right = size_t(nodes_[n].right);
        const float pl = left_probability(nodes_[left], nodes_[right], p);
        if (!(pl >= 0)) return 0;
        const bool go_right = path_[size_t(light)] >> level & 1;
        prob *= go_right ? 1 - pl : pl;
        n = go_right ? right : left;
    }
    return prob;
}

} // namespace umbra
