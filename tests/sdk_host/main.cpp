// Links Interfero::engine (and Interfero::app, for the phantom) from an install prefix: builds a phantom and prints its statistics.
#include <interfero/app/phantom.hpp>

#include <cstdio>

int main() {
  auto v = interfero::app::make_phantom("cell", 16);
  if (!v) return 1;
  auto st = interfero::scene::compute_stats(v.value());
  std::printf("cell 16^3: min %g max %g\n", st.min, st.max);
  return st.max > st.min ? 0 : 1;
}
