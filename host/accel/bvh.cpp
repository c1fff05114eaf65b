#include "accel/bvh.h"

#include <algorithm>
#include <glm/glm.hpp>

#include "scene/scene.h"

namespace ppmcl {
namespace {

using Box = Bounds;

Box bounds(const Primitive& p) {
    Box box = primitiveBounds(p);
    // Flat shapes get a little thickness so the slab test sees them at every angle.
    glm::vec3 extent = box.hi - box.lo;
    glm::vec3 pad = glm::max(glm::abs(box.lo), glm::abs(box.hi)) * 1e-6f +
                    glm::vec3(std::max({extent.x, extent.y, extent.z}) * 1e-5f);
    box.lo -= pad;
    box.hi += pad;
    return box;
}

struct Builder {
    std::vector<Primitive>& primitives;
    std::vector<Box> boxes;
    std::vector<glm::vec3> centroids;
    std::vector<BvhNode>& nodes;
    int leafSize;
    int depth = 0;

    void build(int begin, int end, int level) {
        depth = std::max(depth, level);
        int index = int(nodes.size());
        nodes.push_back({});
        Box box, centroidBox;
        for (int i = begin; i < end; ++i) {
            box.grow(boxes[i]);
            centroidBox.grow(centroids[i]);
        }
        BvhNode node{};
        for (int k = 0; k < 3; ++k) { node.lo[k] = box.lo[k]; node.hi[k] = box.hi[k]; }
        glm::vec3 size = centroidBox.hi - centroidBox.lo;
        if (end - begin <= leafSize || std::max({size.x, size.y, size.z}) <= 0) {
            node.next = begin;
            node.count = end - begin;
            nodes[index] = node;
            return;
        }
        int axis = size.x > size.y ? (size.x > size.z ? 0 : 2) : (size.y > size.z ? 1 : 2);
        int middle = begin + (end - begin) / 2;
        std::vector<int> order(end - begin);
        for (int i = 0; i < end - begin; ++i) order[i] = begin + i;
        std::nth_element(order.begin(), order.begin() + (middle - begin), order.end(),
                         [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
        permute(begin, order);
        build(begin, middle, level + 1);
        node.next = int(nodes.size());
        node.count = 0;
        build(middle, end, level + 1);
        nodes[index] = node;
    }

    void permute(int begin, const std::vector<int>& order) {
        std::vector<Primitive> p;
        std::vector<Box> b;
        std::vector<glm::vec3> c;
        for (int i : order) { p.push_back(primitives[i]); b.push_back(boxes[i]); c.push_back(centroids[i]); }
        std::copy(p.begin(), p.end(), primitives.begin() + begin);
        std::copy(b.begin(), b.end(), boxes.begin() + begin);
        std::copy(c.begin(), c.end(), centroids.begin() + begin);
    }
};

} // namespace

Bvh buildBvh(std::vector<Primitive> primitives, int leafSize) {
    Bvh bvh;
    bvh.primitives = std::move(primitives);
    Builder builder{bvh.primitives, {}, {}, bvh.nodes, leafSize};
    for (const Primitive& p : bvh.primitives) {
        builder.boxes.push_back(bounds(p));
        builder.centroids.push_back((builder.boxes.back().lo + builder.boxes.back().hi) * 0.5f);
    }
    bvh.nodes.reserve(2 * bvh.primitives.size() / std::max(1, leafSize) + 1);
    builder.build(0, int(bvh.primitives.size()), 0);
    bvh.depth = builder.depth;
    return bvh;
}

} // namespace ppmcl
