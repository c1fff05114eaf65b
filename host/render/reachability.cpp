#include "render/reachability.h"

#include <algorithm>
#include <cmath>
#include <iterator>


namespace ppmcl {
namespace {

glm::vec3 vec(float4 v) { return glm::vec3(v.x, v.y, v.z); }

// The largest signed distance from the plane (point, unit normal) of a box's points.
float farthestInFront(const float lo[3], const float hi[3], glm::vec3 point, glm::vec3 normal) {
    glm::vec3 low(lo[0], lo[1], lo[2]), high(hi[0], hi[1], hi[2]);
    glm::vec3 centre = (low + high) * 0.5f, half = (high - low) * 0.5f;
    return glm::dot(centre - point, normal) + glm::dot(half, glm::abs(normal));
}

float farthestInFront(const Primitive& p, glm::vec3 point, glm::vec3 normal) {
    if (p.type == PRIMITIVE_SPHERE) return glm::dot(vec(p.a) - point, normal) + p.a.w;
    if (p.type == PRIMITIVE_INSTANCE) return farthestInFront(&p.a.x, &p.edge1.x, point, normal); // its world box
    glm::vec3 a = vec(p.a), e1 = vec(p.edge1), e2 = vec(p.edge2);
    float d = std::max({glm::dot(a - point, normal), glm::dot(a + e1 - point, normal), glm::dot(a + e2 - point, normal)});
    if (p.type == PRIMITIVE_QUAD) d = std::max(d, glm::dot(a + e1 + e2 - point, normal));
    return d;
}

} // namespace

Reachability::Reachability(const Scene& scene, const Bvh& bvh)
    : scene_(scene), bvh_(bvh) {}

bool Reachability::canReceiveLight(const HitPoint& h) const {
    glm::vec3 point = vec(h.position), normal = vec(h.normal);
    // What lies closer to the plane than the HitPoint's spawn offset (position.w, the float
    // error of its position) is in it.
    float tolerance = h.position.w;
    for (const Light& l : scene_.lights) {
        // An environment reaches every plane; parallel light every one that faces against it.
        if (l.type == LIGHT_ENVIRONMENT) return true;
        if (l.type == LIGHT_DIRECTIONAL) {
            // A sun of angular radius theta reaches planes up to theta past facing away.
            double sine = std::sqrt(double(l.edge2.x) * (2 - l.edge2.x));
            if (glm::dot(vec(l.edge1), normal) < sine) return true;
            continue;
        }
        float radius = l.type == LIGHT_SPHERE ? l.position.w : 0.0f;
        if (glm::dot(vec(l.position) - point, normal) + radius > tolerance) return true;
    }
    // Depth-first over the BVH (left child follows its parent, `next` is the right child),
    // pruning every box that lies wholly behind the plane.
    int stack[64], size = 0;
    if (!bvh_.nodes.empty()) stack[size++] = 0;
    while (size > 0) {
        const BvhNode& node = bvh_.nodes[stack[--size]];
        if (farthestInFront(node.lo, node.hi, point, normal) <= tolerance) continue;
        if (node.count >= 0) { // a leaf (an interior node holds -1 - its split axis)
            for (int i = node.next; i < node.next + node.count; ++i)
                if (farthestInFront(bvh_.primitives[i], point, normal) > tolerance) return true;
            continue;
        }
        int index = int(&node - bvh_.nodes.data());
        if (size + 2 > int(std::size(stack))) return true; // past this stack (a tree near its 64 levels): keep it
        stack[size++] = node.next;
        stack[size++] = index + 1;
    }
    return false;
}

} // namespace ppmcl
