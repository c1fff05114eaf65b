#include "accel/kdtree.h"

#include <algorithm>
#include <cmath>

namespace ppmcl {
namespace {

void build(std::vector<HitPoint>& points, std::vector<KdNode>& nodes, int node, int begin, int end,
           int level, int depth) {
    KdNode& n = nodes[node];
    for (int k = 0; k < 3; ++k) { n.lo[k] = INFINITY; n.hi[k] = -INFINITY; }
    for (int i = begin; i < end; ++i) {
        const float p[3] = {points[i].position.x, points[i].position.y, points[i].position.z};
        for (int k = 0; k < 3; ++k) { n.lo[k] = std::min(n.lo[k], p[k]); n.hi[k] = std::max(n.hi[k], p[k]); }
    }
    if (begin == end) // an empty box: the point-to-box distance is infinite, never entered
        for (int k = 0; k < 3; ++k) { n.lo[k] = 1e30f; n.hi[k] = -1e30f; }
    n.first = begin;
    n.count = level == depth ? end - begin : 0;
    if (level == depth) return;
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (n.hi[k] - n.lo[k] > n.hi[axis] - n.lo[axis]) axis = k;
    int middle = begin + (end - begin) / 2;
    auto coordinate = [axis](const HitPoint& h) { return axis == 0 ? h.position.x : axis == 1 ? h.position.y : h.position.z; };
    std::nth_element(points.begin() + begin, points.begin() + middle, points.begin() + end,
                     [&](const HitPoint& a, const HitPoint& b) { return coordinate(a) < coordinate(b); });
    build(points, nodes, 2 * node + 1, begin, middle, level + 1, depth);
    build(points, nodes, 2 * node + 2, middle, end, level + 1, depth);
}

} // namespace

HitPointTree buildHitPointTree(std::vector<HitPoint>& hitPoints, int leafSize) {
    HitPointTree tree;
    size_t n = hitPoints.size();
    while ((n >> tree.depth) > size_t(leafSize)) ++tree.depth;
    tree.nodes.resize((size_t(2) << tree.depth) - 1);
    build(hitPoints, tree.nodes, 0, 0, int(n), 0, tree.depth);
    return tree;
}

} // namespace ppmcl
