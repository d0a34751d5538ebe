#include "mpi_collective.hpp"

#include <cstdlib>
#include <limits>
#include <string>

#ifdef INTERFERO_HAVE_MPI
// (the C interface only: Open MPI's deprecated C++ bindings would need libmpi_cxx)
#define OMPI_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace interfero::tool {

#ifdef INTERFERO_HAVE_MPI
namespace {

// MPI's user operations are plain functions: the one in flight is reached through this (the
// process makes MPI calls from one thread).
const Collective::OrderedOp* g_ordered = nullptr;

void ordered_op(void* in, void* inout, int* len, MPI_Datatype*) {
  (*g_ordered)(static_cast<const double*>(in), static_cast<double*>(inout), size_t(*len));
}

int checked_count(size_t n) {
  IFO_CHECK(n <= size_t(std::numeric_limits<int>::max()), "{} elements in one MPI call", n);
  return int(n);
}

class MpiCollective final : public Collective {
 public:
  MpiCollective() {
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void sum(std::span<double> x) const override { all(x.data(), x.size(), MPI_DOUBLE, MPI_SUM); }
  void sum(std::span<uint64_t> x) const override { all(x.data(), x.size(), MPI_UINT64_T, MPI_SUM); }
  void min(std::span<double> x) const override { all(x.data(), x.size(), MPI_DOUBLE, MPI_MIN); }
  void max(std::span<double> x) const override { all(x.data(), x.size(), MPI_DOUBLE, MPI_MAX); }

  std::vector<double> gather(std::span<const double> mine) const override {
    const int n = checked_count(mine.size());
    std::vector<int> counts(static_cast<size_t>(size_)), displs(static_cast<size_t>(size_));
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
    size_t total = 0;
    for (int r = 0; r < size_; ++r) {
      displs[size_t(r)] = checked_count(total);
      total += size_t(counts[size_t(r)]);
    }
    std::vector<double> all_values(total);
    MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all_values.data(), counts.data(), displs.data(), MPI_DOUBLE,
                   MPI_COMM_WORLD);
    return all_values;
  }

  uint64_t reduce_ordered(std::span<double> records, size_t record, const OrderedOp& op) const override {
    IFO_CHECK(record > 0 && records.size() % record == 0, "{} doubles in records of {}", records.size(), record);
    MPI_Datatype type;
    MPI_Type_contiguous(checked_count(record), MPI_DOUBLE, &type);
    MPI_Type_commit(&type);
    MPI_Op mpi_op;
    MPI_Op_create(&ordered_op, /*commute=*/0, &mpi_op);  // in rank order: the slabs' order
    g_ordered = &op;
    const int n = checked_count(records.size() / record);
    if (rank_ == 0) MPI_Reduce(MPI_IN_PLACE, records.data(), n, type, mpi_op, 0, MPI_COMM_WORLD);
    else MPI_Reduce(records.data(), nullptr, n, type, mpi_op, 0, MPI_COMM_WORLD);
    g_ordered = nullptr;
    MPI_Op_free(&mpi_op);
    MPI_Type_free(&type);
    // (a reduction tree sends each rank's partial once, combined with its subtree's)
    return rank_ == 0 ? 0 : uint64_t(records.size()) * sizeof(double);
  }

  Status agree(const Status& mine) const override {
    int first = mine.ok() ? size_ : rank_, failed = mine.ok() ? 0 : 1;
    MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == size_) return Ok{};
    MPI_Allreduce(MPI_IN_PLACE, &failed, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
    int kind = 0, length = 0;
    std::string message;
    if (rank_ == first) {
      kind = mine.error().kind == ErrorKind::Input ? 0 : 1;
      message = mine.error().message;
      length = checked_count(message.size());
    }
    MPI_Bcast(&kind, 1, MPI_INT, first, MPI_COMM_WORLD);
    MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
    message.resize(size_t(length));
    MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
    // (when every process failed, the error is everyone's: agreed before, or the same input)
    if (failed < size_) message = "rank " + std::to_string(first) + ": " + message;
    return kind == 0 ? input_error(message) : internal_error(message);
  }

  double broadcast(double x) const override {
    MPI_Bcast(&x, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    return x;
  }

 private:
  void all(void* data, size_t n, MPI_Datatype type, MPI_Op op) const {
    if (n > 0) MPI_Allreduce(MPI_IN_PLACE, data, checked_count(n), type, op, MPI_COMM_WORLD);
  }
  int rank_ = 0, size_ = 1;
};

}  // namespace

std::unique_ptr<MpiWorld> MpiWorld::start_if_launched(int& argc, char**& argv) {
  // Open MPI's launcher sets these in every process it starts (a singleton run has neither).
  if (!std::getenv("OMPI_COMM_WORLD_SIZE") && !std::getenv("PMIX_RANK")) return nullptr;
  MPI_Init(&argc, &argv);
  std::unique_ptr<MpiWorld> w(new MpiWorld());
  w->collective_ = std::make_unique<MpiCollective>();
  return w;
}

MpiWorld::~MpiWorld() {
  collective_.reset();
  MPI_Finalize();
}
#else
std::unique_ptr<MpiWorld> MpiWorld::start_if_launched(int&, char**&) { return nullptr; }
MpiWorld::~MpiWorld() = default;
#endif

}  // namespace interfero::tool
