// Which sides of surfaces light can reach at all. A photon or shadow ray arrives at a HitPoint
// from its front (the side the eye sees), and the vertex it comes from is a light or a
// surface; if every light and every surface lies behind the HitPoint's tangent plane, nothing
// can ever arrive and the HitPoint would only cost queries (Skips::facingAway).
#pragma once
#include <vector>

#include "accel/bvh.h"
#include "scene/scene.h"

namespace ppmcl {

class Reachability {
public:
    // `bvh` is the scene's (its primitive order is the one searched); both must outlive this.
    Reachability(const Scene& scene, const Bvh& bvh);

    // Conservative: true unless nothing lies more than the HitPoint's spawn offset (its
    // position.w) in front of the plane through its position with its normal.
    bool canReceiveLight(const HitPoint& hitPoint) const;

private:
    const Scene& scene_;
    const Bvh& bvh_;
};

} // namespace ppmcl
