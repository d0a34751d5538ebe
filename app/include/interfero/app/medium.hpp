#pragma once
// The medium around a specimen (water, vitreous ice, air): optical path differences are relative to
// it, so the default index map is zero at and below its level. Estimated robustly from the volume's
// border (its six faces, where a specimen rarely reaches): the border voxels' median and spread, and
// a level past their 99th percentile by half its distance from the median.
#include <string>

#include <interfero/scene/volume.hpp>

namespace interfero::app {

struct MediumEstimate {
  double median = 0, noise = 0;  // data units (noise: half the 16th-84th percentile spread)
  double level = 0;              // P99 + (P99 - median) / 2 of the border: f = 0 at and below it
  bool usable = false;           // the level leaves part of the range for the specimen
  std::string describe() const;
};

MediumEstimate estimate_medium(const scene::Volume& v, const scene::VolumeStats& stats);

}  // namespace interfero::app
