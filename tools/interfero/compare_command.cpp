// `interfero compare A B`: two EXR images, or two folders of them (each A/<path>.exr against
// B/<path>.exr), channel by channel by value: the images' sizes, their channels' names and every
// value (bit for bit, NaN equal to NaN), or within --tolerance of each other. One line a file that
// differs, with its worst channel; exit 1 when one does, or when a file has no twin.
#include "commands.hpp"

#include <interfero/io/image_io.hpp>

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstring>
#include <set>

namespace interfero::tool {

namespace {

namespace fs = std::filesystem;

// "" when equal; else what differs.
Result<std::string> compare_exr(const fs::path& a, const fs::path& b, double tolerance) {
  IFO_TRY(x, io::read_exr(a));
  IFO_TRY(y, io::read_exr(b));
  if (x.width != y.width || x.height != y.height)
    return fmt::format("{}x{} against {}x{}", x.width, x.height, y.width, y.height);
  std::set<std::string> names;
  for (const auto& [n, _] : x.channels) names.insert(n);
  for (const auto& [n, _] : y.channels) names.insert(n);
  std::string worst;
  double worst_diff = -1;
  size_t differing = 0;
  for (const auto& n : names) {
    const auto ix = x.channels.find(n), iy = y.channels.find(n);
    if (ix == x.channels.end() || iy == y.channels.end())
      return fmt::format("channel {} only in {}", n, ix == x.channels.end() ? b.string() : a.string());
    const auto &u = ix->second, &v = iy->second;
    double max_diff = 0;
    size_t count = 0;
    for (size_t i = 0; i < u.size(); ++i) {
      if (std::memcmp(&u[i], &v[i], sizeof(float)) == 0 || (std::isnan(u[i]) && std::isnan(v[i]))) continue;
      const double d = std::abs(double(u[i]) - double(v[i]));
      if (!(d <= tolerance)) {
        ++count;
        max_diff = std::max(max_diff, std::isnan(d) ? INFINITY : d);
      }
    }
    differing += count;
    if (count > 0 && max_diff > worst_diff) {
      worst_diff = max_diff;
      worst = fmt::format("channel {}: {} values differ, the largest by {:.9g}", n, count, max_diff);
    }
  }
  if (differing == 0) return std::string();
  return worst;
}

}  // namespace

Status cmd_compare(const std::string& a, const std::string& b, double tolerance) {
  std::error_code ec;
  std::vector<std::pair<fs::path, fs::path>> pairs;
  if (fs::is_directory(a, ec)) {
    if (!fs::is_directory(b, ec)) return input_error(fmt::format("{}: not a folder (as {} is)", b, a));
    for (const auto& e : fs::recursive_directory_iterator(a, ec))
      if (e.is_regular_file() && e.path().extension() == ".exr")
        pairs.emplace_back(e.path(), fs::path(b) / e.path().lexically_relative(a));
    for (const auto& e : fs::recursive_directory_iterator(b, ec))
      if (e.is_regular_file() && e.path().extension() == ".exr" && !fs::exists(fs::path(a) / e.path().lexically_relative(b)))
        pairs.emplace_back(fs::path(a) / e.path().lexically_relative(b), e.path());
    if (pairs.empty()) return input_error(fmt::format("{}: no EXR images in it", a));
  } else {
    pairs.emplace_back(a, b);
  }
  std::sort(pairs.begin(), pairs.end());
  size_t same = 0, differ = 0;
  for (const auto& [x, y] : pairs) {
    if (!fs::exists(x, ec) || !fs::exists(y, ec)) {
      fmt::print("{}: missing\n", (fs::exists(x, ec) ? y : x).string());
      ++differ;
      continue;
    }
    IFO_TRY(why, compare_exr(x, y, tolerance));
    if (why.empty()) {
      ++same;
      continue;
    }
    fmt::print("{}: differs from {}: {}\n", x.string(), y.string(), why);
    ++differ;
  }
  fmt::print("{} of {} images the same{}\n", same, pairs.size(),
             tolerance > 0 ? fmt::format(" (within {:g})", tolerance) : std::string(" (every value)"));
  if (differ > 0) return input_error(fmt::format("{} of {} images differ or have no twin", differ, pairs.size()));
  return Ok{};
}

}  // namespace interfero::tool
