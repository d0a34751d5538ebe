#include <interfero/plugin/mode_registry.hpp>

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <set>

namespace interfero::plugin {

namespace fs = std::filesystem;

LoadedMode::~LoadedMode() {
  if (handle_) dlclose(handle_);
}

std::string mode_file_name(const std::string& name) { return "libifo-mode-" + name + ".so"; }

Result<std::unique_ptr<LoadedMode>> load_mode_file(const fs::path& file, const std::string& expected_name) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return input_error(fmt::format("plugin {}: no such file", file.string()));
  dlerror();
  void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    return input_error(fmt::format("plugin {}: cannot be loaded: {}", file.string(), why ? why : "unknown reason"));
  }
  auto entry = reinterpret_cast<IfoModeEntryFn>(dlsym(handle, IFO_MODE_ENTRY_SYMBOL));
  if (!entry) {
    dlclose(handle);
    return input_error(fmt::format("plugin {}: no symbol {} (not an Interfero mode)", file.string(),
                                   IFO_MODE_ENTRY_SYMBOL));
  }
  const IfoModeTable* table = entry(IFO_MODE_ABI_VERSION);
  auto refuse = [&](std::string why) -> Error {
    dlclose(handle);
    return input_error(fmt::format("plugin {}: {}", file.string(), why));
  };
  if (!table) return refuse("its entry point returned no mode table");
  if (table->abi_version != IFO_MODE_ABI_VERSION)
    return refuse(fmt::format("built for mode ABI version {}, this Interfero speaks version {}; rebuild the mode",
                              table->abi_version, IFO_MODE_ABI_VERSION));
  if (table->struct_size < sizeof(IfoModeTable))
    return refuse(fmt::format("its mode table is {} bytes, ABI version {} needs at least {}", table->struct_size,
                              IFO_MODE_ABI_VERSION, sizeof(IfoModeTable)));
  if (!table->name || !table->id || !table->create || !table->destroy || !table->plan || !table->describe)
    return refuse("its mode table has a missing name or function");
  if (!expected_name.empty() && expected_name != table->name)
    return refuse(fmt::format("provides mode '{}', not '{}'", table->name, expected_name));
  auto schema = ModeSchema::parse(table->params_schema, table->name);
  if (!schema) return refuse(schema.error().message);
  return std::make_unique<LoadedMode>(file, handle, table, std::move(schema).value());
}

ModeRegistry::ModeRegistry(std::vector<fs::path> search_dirs) : dirs_(std::move(search_dirs)) {}

std::vector<fs::path> ModeRegistry::default_search_dirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("INTERFERO_PLUGIN_PATH")) {
    std::string s = env;
    size_t start = 0;
    while (start <= s.size()) {
      size_t end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      if (end > start) dirs.emplace_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path() / "modes");
  return dirs;
}

Result<const LoadedMode*> ModeRegistry::load(const std::string& name) {
  if (auto it = loaded_.find(name); it != loaded_.end()) return static_cast<const LoadedMode*>(it->second.get());
  bool valid = !name.empty();
  for (char c : name) valid = valid && (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_');
  if (!valid) return input_error(fmt::format("'{}' is not a valid mode name", name));
  const std::string file = mode_file_name(name);
  std::vector<std::string> looked;
  for (const auto& d : dirs_) {
    fs::path p = d / file;
    std::error_code ec;
    if (fs::exists(p, ec)) {
      IFO_TRY(mode, load_mode_file(p, name));
      auto* raw = mode.get();
      loaded_[name] = std::move(mode);
      return static_cast<const LoadedMode*>(raw);
    }
    looked.push_back(d.string());
  }
  auto names = available();
  return input_error(fmt::format("unknown mode '{}': no {} in {} (available: {})", name, file,
                                 looked.empty() ? "any plugin folder" : fmt::format("{}", fmt::join(looked, ", ")),
                                 names.empty() ? "none" : fmt::format("{}", fmt::join(names, ", "))));
}

std::vector<std::string> ModeRegistry::available() const {
  std::set<std::string> names;
  const std::string prefix = "libifo-mode-", suffix = ".so";
  for (const auto& d : dirs_) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      std::string f = e.path().filename().string();
      if (f.size() > prefix.size() + suffix.size() && f.rfind(prefix, 0) == 0 &&
          f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0)
        names.insert(f.substr(prefix.size(), f.size() - prefix.size() - suffix.size()));
    }
  }
  return {names.begin(), names.end()};
}

}  // namespace interfero::plugin
