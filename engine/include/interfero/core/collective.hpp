#pragma once
// What a render split over several processes needs of them, so that every process renders with the
// same numbers (the value range, the medium, the empty-space grid) and their partial images combine
// into the single process's: reductions, a gather, an ordered reduction for "over", and agreement on
// failure. The engine knows only this interface; the MPI one is the tool's (tools/interfero/mpi/),
// and a single process is `Collective::single()`, where every call is the identity.
//
// Every rank makes the same calls in the same order with the same sizes (MPI's rule): a call one
// rank skips blocks the others. A rank's own error is therefore reported through agree(), never by
// returning early from between two collective calls.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero {

class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // In place, every rank receiving the result over all ranks.
  virtual void sum(std::span<double> x) const = 0;
  virtual void sum(std::span<uint64_t> x) const = 0;
  virtual void min(std::span<double> x) const = 0;
  virtual void max(std::span<double> x) const = 0;
  // Every rank's `mine`, concatenated in rank order, on every rank (sizes may differ per rank).
  virtual std::vector<double> gather(std::span<const double> mine) const = 0;
  // Records of `record` doubles, combined over the ranks in rank order, the result on rank 0 (the
  // other ranks' `records` are left unspecified): `op(lower, higher, n)` combines n records of the
  // lower ranks' partial result with the higher ranks' into `higher`. op need not commute; it must
  // associate. Returns the bytes this rank sent (for the benchmark's count).
  using OrderedOp = std::function<void(const double* lower, double* higher, size_t n)>;
  virtual uint64_t reduce_ordered(std::span<double> records, size_t record, const OrderedOp& op) const = 0;
  // Every rank passes its own outcome; every rank gets Ok when all were Ok, else the error of the
  // lowest rank that failed (its message prefixed with "rank K: " unless every rank failed).
  virtual Status agree(const Status& mine) const = 0;
  // The same on a step that yields a value: its error, or Ok.
  template <class T>
  Status agree_on(const Result<T>& mine) const {
    return agree(mine.ok() ? Status(Ok{}) : Status(mine.error()));
  }
  // Rank 0's value, on every rank.
  virtual double broadcast(double x) const = 0;

  // One process: every reduction the identity.
  static const Collective& single();
};

}  // namespace interfero
