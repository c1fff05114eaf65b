// What the processes of a distributed render share (MPI ranks, host/distributed/): the batch
// rule reduces exactly, so K processes tracing B photons each equal one tracing K B once the
// per-HitPoint sums of every batch are added across them. The Renderer talks to the other
// processes only through this interface; a build without MPI never creates one.
#pragma once
#include <cstdint>
#include <vector>

#include "util/bytes.h"

namespace ppmcl {

class BatchExchange {
public:
    virtual ~BatchExchange() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;
    virtual int nodeRank() const = 0; // among the processes on this machine: which device it takes
    // Element-wise sums over all processes, in place (every process passes the same sizes).
    virtual void sum(std::vector<uint32_t>& counts, std::vector<double>& flux) = 0;
    // Every process's value, in rank order.
    virtual std::vector<double> gather(double value) = 0;
    // Rank 0's bytes to every process (resized on the others).
    virtual void broadcast(std::vector<unsigned char>& bytes) = 0;
    // Every process's bytes, in rank order, to every process.
    virtual std::vector<std::vector<unsigned char>> gatherBytes(const std::vector<unsigned char>& mine) = 0;
    // Element-wise sums over all processes, at rank 0 only (the others' values are left as they were).
    virtual void sumAtRoot(std::vector<float>& values) = 0;
    // The largest value any process passed: how all stop after the same batch (and know why).
    virtual int agree(int value) = 0;
    // Bytes this process sent and received through sum(), broadcast() and gather() so far.
    virtual uint64_t bytesExchanged() const = 0;
    // Ends every process with `status` (a process that failed: the others must not wait for it).
    [[noreturn]] virtual void abort(int status) = 0;
    bool isRoot() const { return rank() == 0; }
};

// Splits `total` photons into shares proportional to `weights` (measured photons per second;
// equal where none is known yet), largest remainders first, so the shares add up to total.
std::vector<uint64_t> splitByWeight(uint64_t total, const std::vector<double>& weights);

} // namespace ppmcl
