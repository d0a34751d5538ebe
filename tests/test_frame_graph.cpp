// Frame-graph culling and caching, proven by counting pass executions.
#include "test_support.hpp"

#include <interfero/graph/frame_graph.hpp>

using interfero::graph::FrameGraph;
using interfero::graph::PassDesc;

namespace {
struct Counts {
  int cast = 0, interfere = 0, unused = 0, composite = 0;
};

// A PCVR-shaped graph: cast -> (dvr, opd); interfere(opd, dvr) -> final; unused(dvr) -> debug.
void declare(FrameGraph& g, Counts& c, uint64_t cast_params, uint64_t interfere_params) {
  g.begin_frame();
  g.add_pass({"cast", {"volume"}, {"dvr", "opd"}, cast_params, [&] { ++c.cast; }});
  g.add_pass({"interfere", {"opd", "dvr"}, {"final"}, interfere_params, [&] { ++c.interfere; }});
  g.add_pass({"unused", {"dvr"}, {"debug"}, 0, [&] { ++c.unused; }});
}
}  // namespace

TEST_CASE("the frame graph culls every pass whose outputs nothing reads", "[graph]") {
  FrameGraph g;
  Counts c;
  g.set_external("volume", 1);
  declare(g, c, 1, 1);
  REQUIRE(g.compile({"final"}).ok());
  g.execute();
  CHECK(c.cast == 1);
  CHECK(c.interfere == 1);
  CHECK(c.unused == 0);
  REQUIRE(g.culled() == std::vector<std::string>{"unused"});
  CHECK(g.stats("unused").culled == 1);
  CHECK(g.stats("unused").executed == 0);

  // Reading only the ray-cast output culls the interference pass too.
  declare(g, c, 1, 1);
  REQUIRE(g.compile({"dvr"}).ok());
  g.execute();
  CHECK(c.interfere == 1);
  CHECK(c.cast == 1);  // and the cast is cached: nothing changed
}

TEST_CASE("the frame graph re-runs a pass only when its parameters or inputs changed", "[graph]") {
  FrameGraph g;
  Counts c;
  g.set_external("volume", 1);
  for (int frame = 0; frame < 5; ++frame) {
    declare(g, c, 1, 1);
    REQUIRE(g.compile({"final"}).ok());
    g.execute();
  }
  CHECK(c.cast == 1);
  CHECK(c.interfere == 1);
  CHECK(g.stats("cast").cached == 4);

  // Only the interference parameters change (say, the wavelength): the rays are not cast again.
  declare(g, c, 1, 2);
  REQUIRE(g.compile({"final"}).ok());
  g.execute();
  CHECK(c.cast == 1);
  CHECK(c.interfere == 2);
  CHECK(g.executed_this_frame() == std::vector<std::string>{"interfere"});

  // The camera moves: both run, the downstream pass because its input changed.
  declare(g, c, 7, 2);
  REQUIRE(g.compile({"final"}).ok());
  g.execute();
  CHECK(c.cast == 2);
  CHECK(c.interfere == 3);

  // An external input changes (a new volume): everything downstream runs again.
  g.set_external("volume", 2);
  declare(g, c, 7, 2);
  REQUIRE(g.compile({"final"}).ok());
  g.execute();
  CHECK(c.cast == 3);
  CHECK(c.interfere == 4);

  // A culled pass that is needed again later runs once, then caches.
  g.invalidate();
  declare(g, c, 7, 2);
  REQUIRE(g.compile({"final"}).ok());
  g.execute();
  CHECK(c.cast == 4);
}

TEST_CASE("the frame graph refuses broken graphs", "[graph]") {
  FrameGraph g;
  g.begin_frame();
  g.add_pass({"a", {"missing"}, {"x"}, 0, [] {}});
  auto st = g.compile({"x"});
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("'a' reads 'missing'"));

  g.begin_frame();
  g.add_pass({"a", {"y"}, {"x"}, 0, [] {}});
  g.add_pass({"b", {"x"}, {"y"}, 0, [] {}});
  st = g.compile({"x"});
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("cycle"));

  g.begin_frame();
  g.add_pass({"a", {}, {"x"}, 0, [] {}});
  g.add_pass({"b", {}, {"x"}, 0, [] {}});
  st = g.compile({"x"});
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("two producers"));
}
