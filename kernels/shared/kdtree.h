/* Walking the HitPoint kd-tree (see KdNode in types.h) without a stack: in a complete
 * binary tree the next subtree after n is its right sibling, or that of its first ancestor
 * that is a left child. A subtree is entered only if p lies within the largest current
 * radius below it of its bounds, so shrunken radii prune the walk. */
#ifndef PPMCL_KDTREE_H
#define PPMCL_KDTREE_H

#include "geometry.h"

/* The HitPoints' positions in leaf order (xyz; w: the index of its statistics, HitPoint.state,
 * by kdStateBits), which the node buffer holds after
 * the tree's 2 firstLeaf + 1 nodes, two to a node's 32 bytes: the walk tests every HitPoint
 * of a leaf it enters against the photon but updates few, and reads these 4 to a 64-byte
 * cache line, where a HitPoint takes 80 bytes, then the statistics for their current radius (docs/benchmarks.md, "The photon pass"). */
INLINE GLOBAL const float4* kdLeafPoints(GLOBAL const KdNode* nodes, int firstLeaf) {
    return (GLOBAL const float4*)(nodes + 2 * firstLeaf + 1);
}

/* A statistics index as the bits of a float of at least 1: its plain bits are a subnormal,
 * and so would be the square of a tiny float, which the vector arithmetic on a leaf point
 * computes in its unused w lane; on x86 every subnormal result costs a microcode assist (the
 * photon pass ran 10-20 % slower). Indices below 2^30 stay finite. */
#define KD_STATE_BIAS 0x3F800000u
INLINE float kdStateBits(uint state) { return as_float(state + KD_STATE_BIAS); }
INLINE int kdLeafState(float bits) { return (int)(as_uint(bits) - KD_STATE_BIAS); }

/* The subtree after `node` in walk order, or -1 when the walk is over: the right sibling of
 * node or of its first ancestor that is a left child. Numbered from 1 (m = node + 1), right
 * children are odd, so that ancestor is m with its trailing ones shifted out, and its sibling
 * (numbered from 1) is (m + 1) >> ctz(m + 1); ctz as the popcount below the lowest set bit,
 * since OpenCL 1.2 has popcount but no ctz. The loop that climbed a level a step ran a number
 * of times the branch predictor cannot guess (host C++, KdTreeQuery: 0.75x its time;
 * docs/benchmarks.md, "Sixth round"). */
INLINE int kdSkipSubtree(int node) {
    uint next = (uint)node + 2u;
    uint trailingZeros = popcount((next & (0u - next)) - 1u);
    int nextSubtree = (int)(next >> trailingZeros) - 1;
    return nextSubtree == 0 ? -1 : nextSubtree;
}

/* The first leaf at or after `node` in walk order that may hold a HitPoint within its radius
 * of p, or -1. Leaves are the nodes numbered from firstLeaf. Whether a box is entered is as
 * good as random to the branch predictor, so the next node is written as a select, which the
 * compiler may make branch-free. */
INLINE int kdFindLeaf(int node, float3 p, GLOBAL const KdNode* nodes,
                      GLOBAL const float* maxRadius2, int firstLeaf) {
    while (node >= 0) {
        int enter = pointBoxDistance2(p, nodes[node].lo, nodes[node].hi) <= maxRadius2[node];
        if (enter && node >= firstLeaf) return node;
        node = enter ? 2 * node + 1 : kdSkipSubtree(node);
    }
    return -1;
}

#endif
