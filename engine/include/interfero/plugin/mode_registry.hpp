#pragma once
// Finds and loads mode plugins: only the modes a scene names are ever opened.
// Search order: INTERFERO_PLUGIN_PATH (colon-separated folders), then <folder of the binary>/modes.

#include <interfero/core/error.hpp>
#include <interfero/plugin/mode_abi.h>
#include <interfero/plugin/mode_schema.hpp>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace interfero::plugin {

class LoadedMode {
 public:
  LoadedMode(std::filesystem::path path, void* handle, const IfoModeTable* table, ModeSchema schema)
      : path_(std::move(path)), handle_(handle), table_(table), schema_(std::move(schema)) {}
  ~LoadedMode();
  LoadedMode(const LoadedMode&) = delete;
  LoadedMode& operator=(const LoadedMode&) = delete;
  const std::filesystem::path& path() const { return path_; }
  const IfoModeTable& table() const { return *table_; }
  // Its parameters, from the table's params_schema (checked when the plugin was opened).
  const ModeSchema& schema() const { return schema_; }

 private:
  std::filesystem::path path_;
  void* handle_;
  const IfoModeTable* table_;
  ModeSchema schema_;
};

// The file a mode named `name` lives in: libifo-mode-<name>.so
std::string mode_file_name(const std::string& name);

// Opens one plugin file and checks its entry point, ABI version, table size and name.
// `expected_name` empty = accept whatever name the table gives.
Result<std::unique_ptr<LoadedMode>> load_mode_file(const std::filesystem::path& file, const std::string& expected_name);

class ModeRegistry {
 public:
  explicit ModeRegistry(std::vector<std::filesystem::path> search_dirs);
  // The default search dirs: INTERFERO_PLUGIN_PATH entries, then <exe dir>/modes.
  static std::vector<std::filesystem::path> default_search_dirs();

  Result<const LoadedMode*> load(const std::string& name);
  // Names of the modes found on the search path (without opening them).
  std::vector<std::string> available() const;
  const std::vector<std::filesystem::path>& search_dirs() const { return dirs_; }

 private:
  std::vector<std::filesystem::path> dirs_;
  std::map<std::string, std::unique_ptr<LoadedMode>> loaded_;
};

}  // namespace interfero::plugin
