#include <interfero/core/collective.hpp>

namespace interfero {
namespace {

class Single final : public Collective {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void sum(std::span<double>) const override {}
  void sum(std::span<uint64_t>) const override {}
  void min(std::span<double>) const override {}
  void max(std::span<double>) const override {}
  std::vector<double> gather(std::span<const double> mine) const override { return {mine.begin(), mine.end()}; }
  uint64_t reduce_ordered(std::span<double>, size_t, const OrderedOp&) const override { return 0; }
  Status agree(const Status& mine) const override { return mine; }
  double broadcast(double x) const override { return x; }
};

}  // namespace

const Collective& Collective::single() {
  static const Single s;
  return s;
}

}  // namespace interfero
