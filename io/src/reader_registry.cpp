#include <interfero/io/reader.hpp>

#include <fmt/format.h>

namespace interfero::io {

namespace {

// The readers that honour `option`, for the refusal's message: "DICOM, MetaImage and Zarr".
std::string honouring(const std::vector<Reader>& readers, ReadOption option) {
  std::vector<std::string> names;
  for (const auto& r : readers)
    if (r.options & option) names.push_back(r.name);
  if (names.empty()) return "no format";
  std::string out = names.front();
  for (size_t i = 1; i < names.size(); ++i) out += (i + 1 == names.size() ? " and " : ", ") + names[i];
  return out;
}

}  // namespace

const Reader* ReaderRegistry::find(const Source& source) const {
  const Reader* weak = nullptr;
  for (const auto& r : readers_) {
    const Match m = r.sniff(source);
    if (m == Match::strong) return &r;
    if (m == Match::weak && !weak) weak = &r;
  }
  return weak;
}

Result<scene::Volume> ReaderRegistry::read(Source& source) const {
  const Reader* reader = find(source);
  if (!reader) {
    std::string names;
    for (const auto& r : readers_) names += (names.empty() ? "" : ", ") + r.description;
    return input_error(fmt::format("{}: not a volume format Interfero reads ({})", source.name(), names));
  }
  const VolumeReadOptions& o = source.options();
  struct Chosen {
    ReadOption option;
    bool chosen;
    const char* noun;
    int asked;
  };
  for (const Chosen& c : {Chosen{kChannel, o.channel >= 0, "channel", o.channel}, Chosen{kLevel, o.level > 0, "level", o.level},
                          Chosen{kTime, o.time > 0, "time point", o.time}})
    if (c.chosen && !(reader->options & c.option))
      return input_error(fmt::format("{}: {} holds no {}s to choose from ({} {} asked); that option applies to {}",
                                     source.name(), reader->name, c.noun, c.noun, c.asked, honouring(readers_, c.option)));
  source.info().format = reader->name;
  return reader->read(source);
}

}  // namespace interfero::io
