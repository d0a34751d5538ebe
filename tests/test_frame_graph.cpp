// Frame-graph culling and caching, proven by counting pass executions.
#include "test_support.hpp"

#include <interfero/graph/frame_graph.hpp>
#include <interfero/render/resource_pool.hpp>

#include <algorithm>

using interfero::graph::FrameGraph;
using interfero::graph::PassDesc;

namespace {
// A pass's execute that counts its runs, and one that does nothing.
std::function<interfero::Status()> counting(int& n) {
  return [&n]() -> interfero::Status {
    ++n;
    return interfero::Ok{};
  };
}
std::function<interfero::Status()> nothing() {
  return []() -> interfero::Status { return interfero::Ok{}; };
}

struct Counts {
  int cast = 0, interfere = 0, unused = 0, composite = 0;
};

// A PCVR-shaped graph: cast -> (dvr, opd); interfere(opd, dvr) -> final; unused(dvr) -> debug.
void declare(FrameGraph& g, Counts& c, uint64_t cast_params, uint64_t interfere_params) {
  g.begin_frame();
  g.add_pass({"cast", {"volume"}, {"dvr", "opd"}, cast_params, counting(c.cast)});
  g.add_pass({"interfere", {"opd", "dvr"}, {"final"}, interfere_params, counting(c.interfere)});
  g.add_pass({"unused", {"dvr"}, {"debug"}, 0, counting(c.unused)});
}
}  // namespace

TEST_CASE("the frame graph culls every pass whose outputs nothing reads", "[graph]") {
  FrameGraph g;
  Counts c;
  g.set_external("volume", 1);
  declare(g, c, 1, 1);
  REQUIRE(g.compile({"final"}).ok());
  REQUIRE(g.execute().ok());
  CHECK(c.cast == 1);
  CHECK(c.interfere == 1);
  CHECK(c.unused == 0);
  REQUIRE(g.culled() == std::vector<std::string>{"unused"});
  CHECK(g.stats("unused").culled == 1);
  CHECK(g.stats("unused").executed == 0);

  // Reading only the ray-cast output culls the interference pass too.
  declare(g, c, 1, 1);
  REQUIRE(g.compile({"dvr"}).ok());
  REQUIRE(g.execute().ok());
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
    REQUIRE(g.execute().ok());
  }
  CHECK(c.cast == 1);
  CHECK(c.interfere == 1);
  CHECK(g.stats("cast").cached == 4);

  // Only the interference parameters change (say, the wavelength): the rays are not cast again.
  declare(g, c, 1, 2);
  REQUIRE(g.compile({"final"}).ok());
  REQUIRE(g.execute().ok());
  CHECK(c.cast == 1);
  CHECK(c.interfere == 2);
  CHECK(g.executed_this_frame() == std::vector<std::string>{"interfere"});

  // The camera moves: both run, the downstream pass because its input changed.
  declare(g, c, 7, 2);
  REQUIRE(g.compile({"final"}).ok());
  REQUIRE(g.execute().ok());
  CHECK(c.cast == 2);
  CHECK(c.interfere == 3);

  // An external input changes (a new volume): everything downstream runs again.
  g.set_external("volume", 2);
  declare(g, c, 7, 2);
  REQUIRE(g.compile({"final"}).ok());
  REQUIRE(g.execute().ok());
  CHECK(c.cast == 3);
  CHECK(c.interfere == 4);

  // A culled pass that is needed again later runs once, then caches.
  g.invalidate();
  declare(g, c, 7, 2);
  REQUIRE(g.compile({"final"}).ok());
  REQUIRE(g.execute().ok());
  CHECK(c.cast == 4);
}

TEST_CASE("a pass that reads one resource at two bindings is cached like any other", "[graph]") {
  // DICVR's grid twin binds the OPD image twice when the shear has no band along one axis.
  FrameGraph g;
  int runs = 0;
  g.set_external("volume", 1);
  for (int frame = 0; frame < 3; ++frame) {
    g.begin_frame();
    g.add_pass({"cast", {"volume"}, {"opd"}, 1, nothing()});
    g.add_pass({"difference", {"opd", "opd", "opd"}, {"dopd"}, 1, counting(runs)});
    REQUIRE(g.compile({"dopd"}).ok());
    REQUIRE(g.execute().ok());
  }
  CHECK(runs == 1);
  CHECK(g.stats("difference").cached == 2);
}

TEST_CASE("the frame graph refuses broken graphs", "[graph]") {
  FrameGraph g;
  g.begin_frame();
  g.add_pass({"a", {"missing"}, {"x"}, 0, nothing()});
  auto st = g.compile({"x"});
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("'a' reads 'missing'"));

  g.begin_frame();
  g.add_pass({"a", {"y"}, {"x"}, 0, nothing()});
  g.add_pass({"b", {"x"}, {"y"}, 0, nothing()});
  st = g.compile({"x"});
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("cycle"));

  g.begin_frame();
  g.add_pass({"a", {}, {"x"}, 0, nothing()});
  g.add_pass({"b", {}, {"x"}, 0, nothing()});
  st = g.compile({"x"});
  REQUIRE_FALSE(st.ok());
  CHECK_THAT(st.error().message, Catch::Contains("two producers"));
}

TEST_CASE("graph resources pool by shape: a name keeps its resource while used, then lends it", "[graph][pool]") {
  using Pool = interfero::render::ResourcePool<int, int>;
  int made = 0;
  Pool pool([&](const int& shape) -> interfero::Result<int> { return 1000 * shape + ++made; },
            [](const int& shape) { return uint64_t(shape); });
  // "full" stands for the context's full-frame image, bound every frame; lens images share its shape.
  auto frame = [&](const std::vector<std::string>& lens_names, int shape = 4) {
    REQUIRE(pool.bind("full", shape).ok());
    for (const auto& n : lens_names) REQUIRE(pool.bind(n, shape).ok());
    pool.end_frame();
  };
  auto a = pool.bind("lens.10_10", 4).value();
  CHECK(*a.resource == 4001);
  CHECK(*a.tag == 0);
  *a.tag = 77;
  auto again = pool.bind("lens.10_10", 4).value();
  CHECK(again.resource == a.resource);
  CHECK(again.generation == a.generation);
  CHECK(*again.tag == 77);
  frame({});
  // Used again the next frame: still the same resource and generation (a cached pass's results).
  CHECK(pool.bind("lens.10_10", 4).value().generation == a.generation);
  frame({});
  // A frame without that name gives its resource back; the lens's next position takes it up, as a
  // new generation with a cleared tag.
  frame({});
  CHECK(pool.find("lens.10_10") == nullptr);
  auto b = pool.bind("lens.12_10", 4).value();
  CHECK(b.resource == a.resource);
  CHECK(b.generation != a.generation);
  CHECK(*b.tag == 0);
  CHECK(made == 2);  // lens.10_10's and full's
  // A lens dragged across 500 positions, one a frame: a name stays bound through the frame after
  // its last use, so two resources of the shape serve it beside the full frame's (and lens.12_10's
  // while it goes).
  for (int i = 0; i < 500; ++i) {
    frame({"lens." + std::to_string(i)});
    REQUIRE(pool.allocated() <= 4);
  }
  CHECK(pool.allocated() == 3);
  CHECK(made <= 5);
  // Another frame size (a resize): the old shape's resources go as soon as no name has that shape.
  frame({"lens.0"}, 8);
  CHECK(pool.allocated() == 2);
  CHECK(pool.bytes() == 16);
  frame({}, 8);
  frame({}, 8);
  CHECK(pool.allocated() == 1);
  // Nothing used for longer than the idle frames: everything is freed.
  for (int i = 0; i < 3; ++i) pool.end_frame();
  CHECK(pool.allocated() == 0);
  CHECK(pool.bytes() == 0);
}

TEST_CASE("a pass whose outputs moved to another resource runs again, and undeclared passes are forgotten", "[graph][pool]") {
  FrameGraph g;
  g.set_external("volume", 1);
  int runs = 0;
  uint64_t where = 1;
  auto frame = [&](const std::string& name) {
    g.begin_frame();
    PassDesc p{name, {"volume"}, {name + ".out"}, 0, counting(runs)};
    p.bind_outputs = [&]() -> interfero::Result<uint64_t> { return where; };
    g.add_pass(std::move(p));
    REQUIRE(g.compile({name + ".out"}).ok());
    REQUIRE(g.execute().ok());
  };
  frame("cast");
  frame("cast");
  CHECK(runs == 1);  // cached: same parameters, same inputs, outputs where they were
  where = 2;         // the pool handed the output name another image
  frame("cast");
  CHECK(runs == 2);
  frame("cast");
  CHECK(runs == 2);
  const size_t records = g.records();
  // 500 passes whose names encode a lens's rectangle, one a frame: the graph keeps one frame's state.
  for (int i = 0; i < 500; ++i) frame("cast.lens" + std::to_string(i));
  CHECK(runs == 502);
  CHECK(g.records() == records);
}

TEST_CASE("a pass that fails stops the frame with its error and runs again the next frame", "[graph]") {
  // (the renderer's passes fail when the device refuses memory or a descriptor set)
  FrameGraph g;
  Counts c;
  g.set_external("volume", 1);
  bool refuse = true;
  int tries = 0;
  auto frame = [&] {
    g.begin_frame();
    g.add_pass({"cast", {"volume"}, {"dvr", "opd"}, 1, [&]() -> interfero::Status {
                  ++tries;
                  if (refuse) return interfero::internal_error("out of device memory: test");
                  ++c.cast;
                  return interfero::Ok{};
                }});
    g.add_pass({"interfere", {"opd", "dvr"}, {"final"}, 1, counting(c.interfere)});
    REQUIRE(g.compile({"final"}).ok());
    return g.execute();
  };
  auto st = frame();
  REQUIRE_FALSE(st.ok());
  CHECK(st.error().kind == interfero::ErrorKind::Internal);
  CHECK_THAT(st.error().message, Catch::Contains("out of device memory"));
  CHECK(c.interfere == 0);  // nothing after the failed pass ran
  CHECK(g.stats("cast").executed == 0);
  // A pass that ran before and fails later is not cached as if it had run.
  refuse = false;
  REQUIRE(frame().ok());
  CHECK(c.cast == 1);
  CHECK(c.interfere == 1);
  REQUIRE(frame().ok());
  CHECK(tries == 2);  // cached
  g.set_external("volume", 2);
  refuse = true;
  REQUIRE_FALSE(frame().ok());
  refuse = false;
  g.set_external("volume", 2);
  REQUIRE(frame().ok());
  CHECK(tries == 4);  // the failed run did not count: it ran again with the same inputs
  CHECK(c.cast == 2);
  CHECK(c.interfere == 2);
}

TEST_CASE("a pool whose factory fails leaves the name unbound and its counts unchanged", "[graph][pool]") {
  using Pool = interfero::render::ResourcePool<int, int>;
  bool refuse = false;
  Pool pool([&](const int& shape) -> interfero::Result<int> {
              if (refuse) return interfero::internal_error("out of device memory: test");
              return shape;
            },
            [](const int& shape) { return uint64_t(shape); });
  REQUIRE(pool.bind("a", 4).ok());
  refuse = true;
  auto b = pool.bind("b", 8);
  REQUIRE_FALSE(b.ok());
  CHECK_THAT(b.error().message, Catch::Contains("out of device memory"));
  CHECK(pool.find("b") == nullptr);
  CHECK(pool.allocated() == 1);
  CHECK(pool.bytes() == 4);
  CHECK(pool.bind("a", 4).ok());  // what exists is still bound without the factory
  refuse = false;
  REQUIRE(pool.bind("b", 8).ok());
  CHECK(pool.bytes() == 12);
}

TEST_CASE("the frame graph orders passes by their declared reads and writes, with a barrier only at a hazard",
          "[graph][barrier]") {
  FrameGraph g;
  // What was recorded, in order: a pass's name, or "|" for a barrier.
  std::vector<std::string> log;
  g.set_barrier([&log] { log.push_back("|"); });
  auto records = [&log](std::string name) {
    return [&log, name]() -> interfero::Status {
      log.push_back(name);
      return interfero::Ok{};
    };
  };
  g.set_external("volume", 1);
  auto frame = [&](uint64_t lens_params) {
    log.clear();
    g.begin_frame();
    // Two casts that share only the volume (a context and a lens), a pass reading both, one reading
    // that: the casts need no barrier between them.
    g.add_pass({"cast", {"volume"}, {"dvr"}, 1, records("cast")});
    g.add_pass({"lens", {"volume"}, {"opd"}, lens_params, records("lens")});
    g.add_pass({"interfere", {"opd", "dvr"}, {"final"}, 1, records("interfere")});
    g.add_pass({"composite", {"final", "dvr"}, {"shown"}, 1, records("composite")});
    REQUIRE(g.compile({"shown"}).ok());
    REQUIRE(g.execute().ok());
  };
  frame(1);
  REQUIRE(log.size() == 6);
  // (the two casts in either order, with nothing between them)
  CHECK(std::is_permutation(log.begin(), log.begin() + 2, std::vector<std::string>{"cast", "lens"}.begin()));
  CHECK(std::vector<std::string>(log.begin() + 2, log.end()) == std::vector<std::string>{"|", "interfere", "|", "composite"});
  CHECK(g.barriers_last_frame() == 2);
  // Only the lens runs again: it writes what no pass of this frame touched before it, and the
  // passes after it read what it wrote.
  frame(2);
  CHECK(log == std::vector<std::string>{"lens", "|", "interfere", "|", "composite"});
  CHECK(g.barriers_last_frame() == 2);
  // A chain and a pass beside it: one barrier, inside the chain.
  log.clear();
  g.begin_frame();
  g.add_pass({"a", {"volume"}, {"x"}, 1, records("a")});
  g.add_pass({"b", {"x"}, {"y"}, 1, records("b")});
  g.add_pass({"c", {"volume"}, {"z"}, 1, records("c")});
  REQUIRE(g.compile({"y", "z"}).ok());
  REQUIRE(g.execute().ok());
  CHECK(g.barriers_last_frame() == 1);  // (c shares nothing with a or b)
  CHECK(std::count(log.begin(), log.end(), "|") == 1);
}
