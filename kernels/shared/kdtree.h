/* Walking the HitPoint kd-tree (see KdNode in types.h) without a stack: in a complete
 * binary tree the next subtree after n is its right sibling, or that of its first ancestor
 * that is a left child. A subtree is entered only if p lies within the largest current
 * radius below it of its bounds, so shrunken radii prune the walk. */
#ifndef PPMCL_KDTREE_H
#define PPMCL_KDTREE_H

#include "geometry.h"

/* The HitPoints' positions in leaf order (xyz; w unused), which the node buffer holds after
 * the tree's 2 firstLeaf + 1 nodes, two to a node's 32 bytes: the walk tests every HitPoint
 * of a leaf it enters against the photon but updates few, and reads these 4 to a 64-byte
 * cache line, where a HitPoint takes 80 bytes (docs/benchmarks.md, "The photon pass"). */
INLINE GLOBAL const float4* kdLeafPoints(GLOBAL const KdNode* nodes, int firstLeaf) {
    return (GLOBAL const float4*)(nodes + 2 * firstLeaf + 1);
}

/* The subtree after `node` in walk order, or -1 when the walk is over. */
INLINE int kdSkipSubtree(int node) {
    for (;;) {
        if (node == 0) return -1;
        if (node & 1) return node + 1;
        node = (node - 1) >> 1;
    }
}

/* The first leaf at or after `node` in walk order that may hold a HitPoint within its radius
 * of p, or -1. Leaves are the nodes numbered from firstLeaf. */
INLINE int kdFindLeaf(int node, float3 p, GLOBAL const KdNode* nodes,
                      GLOBAL const float* maxRadius2, int firstLeaf) {
    while (node >= 0) {
        if (pointBoxDistance2(p, nodes[node].lo, nodes[node].hi) <= maxRadius2[node]) {
            if (node >= firstLeaf) return node;
            node = 2 * node + 1;
        } else {
            node = kdSkipSubtree(node);
        }
    }
    return -1;
}

#endif
