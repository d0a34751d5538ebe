// Plugin loading: the good, the wrong ABI, the missing symbol, the missing file, the misnamed.
#include "test_support.hpp"

#include <interfero/plugin/mode_registry.hpp>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>

using namespace interfero;
namespace fs = std::filesystem;

namespace {
fs::path test_plugins() { return INTERFERO_TEST_PLUGIN_DIR; }
fs::path modes_dir() { return INTERFERO_MODE_DIR; }
}  // namespace

TEST_CASE("a good mode plugin loads and describes itself", "[plugin]") {
  plugin::ModeRegistry reg({modes_dir()});
  auto m = reg.load("dvr");
  REQUIRE(m.ok());
  CHECK(std::string(m.value()->table().name) == "dvr");
  CHECK(std::string(m.value()->table().id) == "org.interfero.dvr");
  CHECK(m.value()->table().abi_version == IFO_MODE_ABI_VERSION);
  // Loading twice gives the same instance: a library is opened once.
  auto again = reg.load("dvr");
  REQUIRE(again.ok());
  CHECK(again.value() == m.value());
  auto names = reg.available();
  CHECK(std::find(names.begin(), names.end(), "dvr") != names.end());
}

TEST_CASE("incompatible or broken plugins are refused with the file and the reason", "[plugin]") {
  auto bad = plugin::load_mode_file(test_plugins() / "libifo-mode-badabi.so", "badabi");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("libifo-mode-badabi.so") &&
                                      Catch::Contains("built for mode ABI version 99") &&
                                      Catch::Contains("speaks version 2"));

  // A mode of the first ABI (a closed set of channels, fixed-size names) is refused the same way.
  auto old = plugin::load_mode_file(test_plugins() / "libifo-mode-oldabi.so", "oldabi");
  REQUIRE_FALSE(old.ok());
  CHECK_THAT(old.error().message, Catch::Contains("built for mode ABI version 1,") && Catch::Contains("speaks version 2"));

  auto small = plugin::load_mode_file(test_plugins() / "libifo-mode-smalltable.so", "smalltable");
  REQUIRE_FALSE(small.ok());
  CHECK_THAT(small.error().message, Catch::Contains("mode table is 16 bytes"));

  auto nosym = plugin::load_mode_file(test_plugins() / "libifo-mode-noentry.so", "noentry");
  REQUIRE_FALSE(nosym.ok());
  CHECK_THAT(nosym.error().message, Catch::Contains("no symbol interfero_mode_entry"));

  auto missing = plugin::load_mode_file(test_plugins() / "libifo-mode-absent.so", "absent");
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Catch::Contains("libifo-mode-absent.so: no such file"));

  auto misnamed = plugin::load_mode_file(modes_dir() / "libifo-mode-dvr.so", "pcvr");
  REQUIRE_FALSE(misnamed.ok());
  CHECK_THAT(misnamed.error().message, Catch::Contains("provides mode 'dvr', not 'pcvr'"));

  // Not a shared library at all.
  auto dir = test::scratch_dir("plugin_garbage");
  { std::ofstream(dir / "libifo-mode-garbage.so") << "this is not ELF"; }
  auto garbage = plugin::load_mode_file(dir / "libifo-mode-garbage.so", "garbage");
  REQUIRE_FALSE(garbage.ok());
  CHECK_THAT(garbage.error().message, Catch::Contains("cannot be loaded"));
}

TEST_CASE("an unknown mode names where it looked and what is there", "[plugin]") {
  plugin::ModeRegistry reg({modes_dir()});
  auto m = reg.load("nosuchmode");
  REQUIRE_FALSE(m.ok());
  CHECK_THAT(m.error().message, Catch::Contains("unknown mode 'nosuchmode'") && Catch::Contains("available: ") &&
                                    Catch::Contains("dvr"));
  CHECK_FALSE(reg.load("../etc/passwd").ok());
}

TEST_CASE("INTERFERO_PLUGIN_PATH folders come before the binary's own", "[plugin]") {
  setenv("INTERFERO_PLUGIN_PATH", (test_plugins().string() + ":/nonexistent").c_str(), 1);
  auto dirs = plugin::ModeRegistry::default_search_dirs();
  unsetenv("INTERFERO_PLUGIN_PATH");
  REQUIRE(dirs.size() == 3);
  CHECK(dirs[0] == test_plugins());
  CHECK(dirs[1] == "/nonexistent");
  CHECK(dirs[2].filename() == "modes");
}

TEST_CASE("the built-in modes describe their parameters, and a malformed schema is refused", "[plugin]") {
  auto pcvr = plugin::load_mode_file(modes_dir() / "libifo-mode-pcvr.so", "pcvr");
  REQUIRE(pcvr.ok());
  const auto& ps = pcvr.value()->schema();
  REQUIRE(ps.described());
  REQUIRE(ps.find("wavelength"));
  CHECK(ps.find("wavelength")->type == "length_or_auto");
  CHECK(ps.find("modulation")->hi == 1.0);
  auto mw = plugin::load_mode_file(modes_dir() / "libifo-mode-dicvr-mw.so", "dicvr-mw");
  REQUIRE(mw.ok());
  CHECK(mw.value()->schema().find("wavelength_points")->type == "screen_points");
  CHECK(mw.value()->schema().find("wavelength") == nullptr);
  CHECK(mw.value()->schema().find("form")->choices.size() == 2);
  auto dvr = plugin::load_mode_file(modes_dir() / "libifo-mode-dvr.so", "dvr");
  REQUIRE(dvr.ok());
  CHECK(dvr.value()->schema().described());
  CHECK(dvr.value()->schema().params().empty());

  // Display names: the schema's own ("fringe footprint", not the clipped "fringe_footprin"), else
  // the identifier's words.
  CHECK(ps.find("fringe_footprint_px")->label == "fringe footprint");
  CHECK(ps.find("phase_rad")->label == "phase");
  CHECK(plugin::ModeSchema::parse(R"([{"name": "two_words", "type": "bool"}])", "m").value().find("two_words")->label ==
        "two words");

  // Checks of values and of scene objects, with the JSON path.
  CHECK(plugin::ModeSchema::check(*ps.find("modulation"), 1.5) == "1.5 is out of range [0, 1]");
  CHECK(plugin::ModeSchema::check(*ps.find("wavelength"), "auto").empty());
  CHECK_THAT(plugin::ModeSchema::check(*ps.find("wavelength"), -1.0), Catch::Contains("positive length"));
  auto bad = ps.validate(nlohmann::json{{"gian", 1}}, "$.modes.pcvr");
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("$.modes.pcvr.gian: unknown parameter (it takes wavelength, phase_rad"));

  // Schemas the host refuses, with the reason.
  CHECK_THAT(plugin::ModeSchema::parse("{not json", "m").error().message, Catch::Contains("is not valid JSON"));
  CHECK_THAT(plugin::ModeSchema::parse(R"([{"name": "x", "type": "vector"}])", "m").error().message,
             Catch::Contains("unknown type vector"));
  CHECK_THAT(plugin::ModeSchema::parse(R"([{"name": "x", "type": "number", "range": [0, 1], "default": 3}])", "m").error().message,
             Catch::Contains("a default that is not valid: 3 is out of range [0, 1]"));
  CHECK_FALSE(plugin::ModeSchema::parse(nullptr, "m").value().described());
}

TEST_CASE("no mode name remains in tools/: what the tools choose is data, what they offer comes from schemas", "[plugin]") {
  // The modes this tree builds, by the interfero_add_mode(NAME …) calls of their folders (a family's
  // folder builds several); a name in quotes ("dvr", "pcvr.", "dicvr@") in a source of tools/ (the
  // mode template aside) would mean a tool knows that mode.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(test::source_dir() / "modes")) {
    std::ifstream cm(e.path() / "CMakeLists.txt");
    const std::string text((std::istreambuf_iterator<char>(cm)), std::istreambuf_iterator<char>());
    const std::string call = "interfero_add_mode(";
    for (size_t at = text.find(call); at != std::string::npos; at = text.find(call, at + 1)) {
      const size_t from = at + call.size(), to = text.find_first_of(" )", from);
      names.push_back(text.substr(from, to - from));
    }
  }
  REQUIRE(names.size() >= 5);
  std::vector<std::string> hits;
  for (const auto& e : fs::recursive_directory_iterator(test::source_dir() / "tools")) {
    if (!e.is_regular_file() || e.path().string().find("mode-template") != std::string::npos) continue;
    const auto ext = e.path().extension();
    if (ext != ".cpp" && ext != ".hpp" && ext != ".h") continue;
    std::ifstream f(e.path());
    std::string line;
    for (int n = 1; std::getline(f, line); ++n)
      for (const auto& m : names)
        for (const char* after : {"\"", ".", "@"})
          if (line.find("\"" + m + after) != std::string::npos)
            hits.push_back(fmt::format("{}:{}: {}", e.path().lexically_relative(test::source_dir()).string(), n, line));
  }
  INFO(fmt::format("{} lines name a mode:\n{}", hits.size(), fmt::join(hits, "\n")));
  CHECK(hits.empty());
}
