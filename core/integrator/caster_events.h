#pragma once
// How a path goes on at its first event with a FRESH caster (docs/estimator.md §2.2):
// shadow_layers.caster_events as a policy the path asks, instead of flags threaded through it.
//   choose       the paper's: skip with probability p (weight 1/p), else interact (1/(1-p));
//   split        interact with weight 1 and trace the skip branch, weight 1 too, after the path
//                (a path splits at most once per caster, and only while it has skipped nothing);
//   light first  take the event's emission and next-event estimate as the interact branch's,
//                weight 1, then choose;
//   auto         split at media (the skip branch, out of the medium, is cheap beside the
//                scattering inside), light first at surfaces (there it is a whole new path).
#include <cstdint>

#include "core/scene/scene.h"

namespace umbra {

class CasterEventPolicy {
public:
    enum class Action { Choose, Split, LightFirst };

    explicit CasterEventPolicy(CasterEvents events) : events_(events) {}

    // What to do at caster c's event: `medium` says the caster is a medium, `skipped_any`
    // whether the path has skipped a caster already, `room` whether a branch can be kept.
    Action decide(bool medium, bool skipped_any, bool room) const {
        if (events_ == CasterEvents::Choose) return Action::Choose;
        const bool splits =
            !skipped_any && room &&
            (events_ == CasterEvents::Split || (events_ == CasterEvents::Auto && medium));
        return splits ? Action::Split : Action::LightFirst;
    }

    // Light first: caster c's choice waits for the event's light; its skip branch will take
    // its sample dimensions from `dimension` (those the event's light used, so that it draws
    // from the same stratified dimensions as "choose").
    void defer(int c, uint32_t dimension) { deferred_ = c, dimension_ = dimension; }
    // The caster whose choice waits, or -1.
    int deferred() const { return deferred_; }
    uint32_t deferred_dimension() const { return dimension_; }
    // The deferred choice is being made: nothing waits any more.
    int take() {
        const int c = deferred_;
        deferred_ = -1;
        return c;
    }

private:
    CasterEvents events_;
    int deferred_ = -1;
    uint32_t dimension_ = 0;
};

} // namespace umbra
