#pragma once
// The refractive-index map n = 1 + f(D): piecewise linear in the data value, constant beyond its
// first and last point. Stored over the normalised value t = (D - min)/(max - min) that the ray loop
// reads. The default is linear: f = delta_n * (D - lo)/(hi - lo), clamped to [0, delta_n], with lo
// and hi the data range; a curve can zero out a range of the volume (f = 0 there adds no OPD).

#include <vector>

#include <interfero/core/error.hpp>
#include <interfero/scene/volume.hpp>

namespace interfero::scene {

struct IndexPoint {
  double t = 0;  // normalised data value
  double f = 0;  // index difference to the medium, dimensionless
};

class IndexMap {
 public:
  static constexpr int kMaxPoints = 16;
  static Result<IndexMap> create(std::vector<IndexPoint> points);
  // f = delta_n * (D - lo)/(hi - lo) clamped, lo/hi in data units, mapped onto t with the volume's range.
  static Result<IndexMap> linear(double delta_n, double lo, double hi, const VolumeStats& stats);
  // A curve given in data units: (D_i, f_i).
  static Result<IndexMap> curve(const std::vector<std::pair<double, double>>& points, const VolumeStats& stats);

  double evaluate(double t) const;
  const std::vector<IndexPoint>& points() const { return points_; }
  // Normalised values where f has a kink (where an exact integral must split).
  std::vector<double> kinks() const;

 private:
  std::vector<IndexPoint> points_{{0, 0}, {1, 0.03}};
};

}  // namespace interfero::scene
