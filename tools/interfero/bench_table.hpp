#pragma once
// `interfero bench --table`: the method's timing table (the modes assets/bench/bench.json names, on
// three specimens of the method's sizes, 640x480, step 1 voxel) with each mode's ratio to the first.
#include <string>

#include "commands.hpp"

namespace interfero::tool {

Status cmd_bench_table(const GlobalOptions& g, const BenchOptions& b, const std::string& dir, bool only_small);

}  // namespace interfero::tool
