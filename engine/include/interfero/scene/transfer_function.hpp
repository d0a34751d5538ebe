#pragma once
// 1D RGBA transfer function over the normalised data value t = (v - lo)/(hi - lo) in [0, 1]:
// piecewise-linear between control points, constant beyond the first and last. Opacity is per
// unit of path length of one voxel of the smallest spacing (the ray loop corrects it for its step).

#include <array>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::scene {

struct TfPoint {
  double t = 0;
  std::array<double, 4> rgba{0, 0, 0, 0};  // linear colour, opacity per voxel length
};

class TransferFunction {
 public:
  static Result<TransferFunction> create(std::vector<TfPoint> points);
  // The default, tuned to the bundled cell specimen.
  static TransferFunction default_tf();

  std::array<double, 4> evaluate(double t) const;
  const std::vector<TfPoint>& points() const { return points_; }

  // The ray loop evaluates the function exactly from its points (a uniform block of this many).
  static constexpr int kMaxPoints = 32;

 private:
  std::vector<TfPoint> points_;
};

}  // namespace interfero::scene
