// The processes of a distributed render, over MPI. Only the main thread calls MPI (the
// Renderer's per-device threads do not), so MPI_THREAD_FUNNELED is all it asks for. A process
// that dies makes mpirun (or srun) end the others: MPI's default error handler is fatal, so
// no process waits forever on a collective that a dead one will never join.
#include <mpi.h>

#include <algorithm>
#include <climits>
#include <stdexcept>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "distributed/distributed.h"
#include "distributed/launch_environment.h"

namespace ppmcl {
namespace {

class MpiExchange : public BatchExchange {
public:
    MpiExchange() {
        int provided = 0;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
        MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
        MPI_Comm_size(MPI_COMM_WORLD, &size_);
        MPI_Comm node;
        MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
        MPI_Comm_rank(node, &nodeRank_);
        MPI_Comm_free(&node);
    }
    ~MpiExchange() override { MPI_Finalize(); }

    int rank() const override { return rank_; }
    int size() const override { return size_; }
    int nodeRank() const override { return nodeRank_; }

    void sum(std::vector<uint32_t>& counts, std::vector<double>& flux) override {
        allreduce(counts.data(), counts.size(), MPI_UINT32_T, sizeof(uint32_t), MPI_SUM);
        allreduce(flux.data(), flux.size(), MPI_DOUBLE, sizeof(double), MPI_SUM);
    }

    std::vector<double> gather(double value) override {
        std::vector<double> values(size_t(size_), 0.0);
        MPI_Allgather(&value, 1, MPI_DOUBLE, values.data(), 1, MPI_DOUBLE, MPI_COMM_WORLD);
        bytes_ += sizeof(double) * (1 + values.size());
        return values;
    }

    void broadcast(std::vector<unsigned char>& bytes) override {
        uint64_t count = bytes.size();
        MPI_Bcast(&count, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
        bytes.resize(count);
        // MPI counts are ints: in pieces below 2^31.
        for (uint64_t offset = 0; offset < count; offset += INT_MAX) {
            int piece = int(std::min<uint64_t>(count - offset, INT_MAX));
            MPI_Bcast(bytes.data() + offset, piece, MPI_UNSIGNED_CHAR, 0, MPI_COMM_WORLD);
        }
        bytes_ += count;
    }

    std::vector<std::vector<unsigned char>> gatherBytes(const std::vector<unsigned char>& mine) override {
        if (mine.size() > size_t(INT_MAX)) throw std::runtime_error("gatherBytes: more than 2 GiB from one process");
        int count = int(mine.size());
        std::vector<int> counts(size_t(size_), 0), offsets(size_t(size_), 0);
        MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
        size_t total = 0;
        for (int r = 0; r < size_; ++r) {
            if (total > size_t(INT_MAX)) throw std::runtime_error("gatherBytes: more than 2 GiB in all");
            offsets[size_t(r)] = int(total);
            total += size_t(counts[size_t(r)]);
        }
        std::vector<unsigned char> all(total);
        MPI_Allgatherv(mine.data(), count, MPI_UNSIGNED_CHAR, all.data(), counts.data(), offsets.data(), MPI_UNSIGNED_CHAR,
                       MPI_COMM_WORLD);
        bytes_ += mine.size() + total;
        std::vector<std::vector<unsigned char>> parts;
        for (int r = 0; r < size_; ++r)
            parts.emplace_back(all.begin() + offsets[size_t(r)], all.begin() + offsets[size_t(r)] + counts[size_t(r)]);
        return parts;
    }

    void sumAtRoot(std::vector<float>& values) override {
        for (size_t offset = 0; offset < values.size(); offset += INT_MAX) {
            int piece = int(std::min<size_t>(values.size() - offset, INT_MAX));
            if (rank_ == 0) MPI_Reduce(MPI_IN_PLACE, values.data() + offset, piece, MPI_FLOAT, MPI_SUM, 0, MPI_COMM_WORLD);
            else MPI_Reduce(values.data() + offset, nullptr, piece, MPI_FLOAT, MPI_SUM, 0, MPI_COMM_WORLD);
        }
        bytes_ += values.size() * sizeof(float);
    }

    int agree(int value) override {
        int largest = value;
        MPI_Allreduce(&value, &largest, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
        bytes_ += 2 * sizeof(int);
        return largest;
    }

    uint64_t bytesExchanged() const override { return bytes_; }

    [[noreturn]] void abort(int status) override {
        MPI_Abort(MPI_COMM_WORLD, status);
        std::_Exit(status);
    }

private:
    // In place, in pieces below 2^31 elements; counted once sent and once received.
    void allreduce(void* data, size_t count, MPI_Datatype type, size_t elementBytes, MPI_Op op) {
        auto* bytes = static_cast<unsigned char*>(data);
        for (size_t offset = 0; offset < count; offset += INT_MAX) {
            int piece = int(std::min<size_t>(count - offset, INT_MAX));
            MPI_Allreduce(MPI_IN_PLACE, bytes + offset * elementBytes, piece, type, op, MPI_COMM_WORLD);
        }
        bytes_ += 2 * count * elementBytes;
    }

    int rank_ = 0, size_ = 1, nodeRank_ = 0;
    uint64_t bytes_ = 0;
};

} // namespace

std::unique_ptr<BatchExchange> joinDistributedRun() {
    // Started by hand, a process renders alone, as in a build without MPI (and MPI is never
    // started: a singleton MPI_Init may try to spawn a daemon).
    if (launchedProcessCount() == 0) return nullptr;
    return std::make_unique<MpiExchange>();
}

bool builtWithMpi() { return true; }

} // namespace ppmcl
