#pragma once
// A medium made black (`--black`): the same extinction, no scattering, no emission. A view over
// the medium rather than a change to it, since instances and other objects may share it.
#include <memory>

#include "core/media/medium.h"

namespace umbra {

class BlackMedium final : public Medium {
public:
    explicit BlackMedium(std::shared_ptr<const Medium> inner) : inner_(std::move(inner)) {
        albedo = Rgb(0.0f);
        g = inner_->g;
        chroma = inner_->chroma;
        emissive = false;
    }
    void march(const Ray& ray, float tmin, float tmax, MajorantVisitor& visitor) const override {
        inner_->march(ray, tmin, tmax, visitor);
    }
    float sigma_t(const Vec3& p, float time) const override { return inner_->sigma_t(p, time); }
    bool homogeneous() const override { return inner_->homogeneous(); }
    Bounds3 world_bounds() const override { return inner_->world_bounds(); }
    Rgb albedo_at(const Vec3&, float) const override { return Rgb(0.0f); }

private:
    std::shared_ptr<const Medium> inner_;
};

} // namespace umbra
