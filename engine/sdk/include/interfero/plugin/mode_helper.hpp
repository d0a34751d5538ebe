#pragma once
// Mode-side C++ helper: write a mode as a class, export it as the C table with one macro.
// Every exception is caught here, at the boundary, and turned into an IfoStatus and a message.
//
//   class MyMode : public interfero::mode::Mode { ... };
//   IFO_EXPORT_MODE(MyMode, "mine", "org.example.mine", "What it shows", "1.0")

#include <interfero/plugin/mode_abi.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <cstring>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace interfero::mode {

// A mistake in the user's input, reported as an input error (exit code 1), e.g. a request the host
// refused as an input error (the host logs why).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A bad parameter: an input error whose `what()` starts with the JSON path relative to the mode's
// object, e.g. "$.wavelength: must be positive".
struct ParamError : InputError {
  using InputError::InputError;
};

// Strict reader over the mode's parameter object: every key must be consumed, or finish() throws.
class Params {
 public:
  explicit Params(const char* json_text) {
    try {
      json_ = nlohmann::json::parse(json_text ? json_text : "{}");
    } catch (const std::exception& e) {
      throw ParamError(std::string("$: not valid JSON: ") + e.what());
    }
    if (!json_.is_object()) throw ParamError("$: mode parameters must be a JSON object");
  }
  bool has(const char* key) const { return json_.contains(key); }
  double number(const char* key, double fallback) {
    if (!json_.contains(key)) return fallback;
    used_.insert(key);
    const auto& v = json_[key];
    if (!v.is_number()) throw ParamError(std::string("$.") + key + ": must be a number");
    return v.get<double>();
  }
  std::string string(const char* key, const std::string& fallback) {
    if (!json_.contains(key)) return fallback;
    used_.insert(key);
    const auto& v = json_[key];
    if (!v.is_string()) throw ParamError(std::string("$.") + key + ": must be a string");
    return v.get<std::string>();
  }
  const nlohmann::json& raw(const char* key) {
    used_.insert(key);
    return json_.at(key);
  }
  void finish() const {
    for (const auto& [k, v] : json_.items())
      if (!used_.count(k)) throw ParamError("$." + k + ": unknown parameter");
  }

 private:
  nlohmann::json json_;
  std::set<std::string> used_;
};

// Describes one compute pass of a mode's own; owns the strings and bytes the C descriptor points at.
//   auto out = planner.add_pass(Pass("tint", shaders::k_tint, shaders::k_tint_name)
//                                   .input(dvr).output("tint", IFO_FORMAT_RGBA32F).params(p));
//   IfoResource tint = out[0];
class Pass {
 public:
  Pass(std::string name, const char* glsl_source, std::string source_name)
      : name_(std::move(name)), source_(glsl_source), source_name_(std::move(source_name)) {}
  // A channel, an earlier pass's output, or IFO_RESOURCE_VOLUME (the volume: an own-loop pass).
  Pass& input(IfoResource resource) {
    inputs_.push_back(resource);
    return *this;
  }
  // An output named within the mode (the host makes the name unique in the frame).
  Pass& output(const std::string& name, IfoFormat format) {
    outputs_.push_back(name);
    formats_.push_back(uint32_t(format));
    return *this;
  }
  // The Params block at binding 15: a std140-compatible struct.
  template <class T>
  Pass& params(const T& block) {
    const auto* p = reinterpret_cast<const unsigned char*>(&block);
    params_.assign(p, p + sizeof(T));
    return *this;
  }
  // Output size in pixels (default: the frame's); 1x1 makes a one-workgroup reduction.
  Pass& size(uint32_t width, uint32_t height) {
    width_ = width;
    height_ = height;
    return *this;
  }
  const std::string& name() const { return name_; }
  // The C descriptor, valid while this Pass lives.
  IfoPassDesc desc() {
    out_ptrs_.clear();
    for (const auto& s : outputs_) out_ptrs_.push_back(s.c_str());
    IfoPassDesc d{};
    d.struct_size = sizeof(d);
    d.name = name_.c_str();
    d.glsl_source = source_;
    d.source_name = source_name_.c_str();
    d.inputs = inputs_.data();
    d.input_count = uint32_t(inputs_.size());
    d.output_names = out_ptrs_.data();
    d.output_formats = formats_.data();
    d.output_count = uint32_t(out_ptrs_.size());
    d.params = params_.empty() ? nullptr : params_.data();
    d.params_size = uint32_t(params_.size());
    d.output_width = width_;
    d.output_height = height_;
    return d;
  }

 private:
  std::string name_;
  const char* source_;
  std::string source_name_;
  std::vector<IfoResource> inputs_;
  std::vector<std::string> outputs_;
  std::vector<uint32_t> formats_;
  std::vector<unsigned char> params_;
  std::vector<const char*> out_ptrs_;
  uint32_t width_ = 0, height_ = 0;
};

// A piecewise-linear map of the normalised value, as (v, y) points.
using Map = std::vector<IfoMapPoint>;

// Describes one ray-cast channel (mode_abi.h's IfoChannelDesc); owns what the descriptor points at.
//   Channel("org.example.xray.absorption").map(kappa).store_glsl(k_store, "xray_store.glsl")
//   Channel("org.example.mip.max", k_mip, "mip_channel.glsl").combine(IFO_COMBINE_MAX).empty(ramp)
class Channel {
 public:
  // A PIECEWISE_LINEAR channel (set its map with map()); one float of state, summed.
  explicit Channel(std::string identity) : identity_(std::move(identity)) { integrand_ = IFO_INTEGRAND_PIECEWISE_LINEAR; }
  // A GLSL channel whose source defines the hooks.
  Channel(std::string identity, std::string glsl, std::string source_name)
      : identity_(std::move(identity)), source_(std::move(glsl)), source_name_(std::move(source_name)) {
    integrand_ = IFO_INTEGRAND_GLSL;
  }
  Channel& map(Map m) {
    map_ = std::move(m);
    return *this;
  }
  // For a PIECEWISE_LINEAR channel: the source defining only IFO_CH(store).
  Channel& store_glsl(std::string glsl, std::string source_name) {
    source_ = std::move(glsl);
    source_name_ = std::move(source_name);
    return *this;
  }
  Channel& combine(IfoCombine c) {
    combine_ = c;
    return *this;
  }
  Channel& state(uint32_t floats) {
    state_ = floats;
    return *this;
  }
  Channel& format(IfoFormat f) {
    format_ = f;
    return *this;
  }
  Channel& flags(uint32_t f) {
    flags_ |= f;
    return *this;
  }
  Channel& empty(Map m) {
    empty_ = std::move(m);
    return *this;
  }
  Channel& neighbourhood(float voxels) {
    neighbourhood_ = voxels;
    return *this;
  }
  // IFO_PARAM(i) in the hooks: an array of vec4 (std140).
  template <class T>
  Channel& params(const T& block) {
    static_assert(sizeof(T) % 16 == 0, "channel parameters are vec4s");
    const auto* p = reinterpret_cast<const unsigned char*>(&block);
    params_.assign(p, p + sizeof(T));
    return *this;
  }
  Channel& params_bytes(const void* data, size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    params_.assign(p, p + size);
    return *this;
  }
  IfoChannelDesc desc() const {
    IfoChannelDesc d{};
    d.struct_size = sizeof(d);
    d.identity = identity_.c_str();
    d.glsl_source = source_.empty() ? nullptr : source_.c_str();
    d.source_name = source_name_.c_str();
    d.integrand = integrand_;
    d.combine = combine_;
    d.state_size = state_;
    d.flags = flags_;
    d.output_format = format_;
    d.params = params_.empty() ? nullptr : params_.data();
    d.params_size = uint32_t(params_.size());
    d.map = map_.empty() ? nullptr : map_.data();
    d.map_count = uint32_t(map_.size());
    d.empty_map = empty_.empty() ? nullptr : empty_.data();
    d.empty_map_count = uint32_t(empty_.size());
    d.neighbourhood_voxels = neighbourhood_;
    return d;
  }

 private:
  std::string identity_, source_, source_name_;
  uint32_t integrand_ = IFO_INTEGRAND_GLSL, combine_ = IFO_COMBINE_SUM, state_ = 1, flags_ = 0,
           format_ = IFO_FORMAT_R32F;
  std::vector<unsigned char> params_;
  Map map_, empty_;
  float neighbourhood_ = 0;
};

// Describes a mode's image; owns what the C descriptor points at.
//   planner.set_output(Output(color, 0, 2).extra(opd, "opd", unit).scalar(lambda, "wavelength"));
class Output {
 public:
  // `color`: the RGBA32F resource; [lo, hi] its display range (mapped to the PNG's [0, 1]).
  Output(IfoResource color, float lo, float hi) : color_(color), lo_(lo), hi_(hi) {}
  // An R32F resource of the frame's size, written into the EXR as channel `name` in `unit`.
  Output& extra(IfoResource resource, const std::string& name, const std::string& unit) {
    extra_.push_back(resource);
    extra_text_.push_back({name, unit});
    return *this;
  }
  // A 1x1 R32F resource read back as the number `name` (logged and written into the header).
  Output& scalar(IfoResource resource, const std::string& name) {
    scalars_.push_back(resource);
    scalar_names_.push_back(name);
    return *this;
  }
  IfoOutputDesc desc() {
    names_.clear(), units_.clear(), snames_.clear();
    for (const auto& e : extra_text_) names_.push_back(e[0].c_str()), units_.push_back(e[1].c_str());
    for (const auto& e : scalar_names_) snames_.push_back(e.c_str());
    IfoOutputDesc o{};
    o.struct_size = sizeof(o);
    o.color = color_;
    o.display_lo = lo_;
    o.display_hi = hi_;
    o.extra = extra_.data();
    o.extra_channel_names = names_.data();
    o.extra_channel_units = units_.data();
    o.extra_count = uint32_t(extra_.size());
    o.scalars = scalars_.data();
    o.scalar_names = snames_.data();
    o.scalar_count = uint32_t(scalars_.size());
    return o;
  }

 private:
  IfoResource color_;
  float lo_, hi_;
  std::vector<IfoResource> extra_, scalars_;
  std::vector<std::array<std::string, 2>> extra_text_;
  std::vector<std::string> scalar_names_;
  std::vector<const char*> names_, units_, snames_;
};

// The scene's transfer function and index map as the frame gives them.
inline Map index_map(const IfoFrameInfo& f) { return Map(f.index_map, f.index_map + f.index_map_count); }

// What a mode sees of the host while planning a frame.
class Planner {
 public:
  Planner(const IfoHostApi* host, IfoPlanBuilder* builder) : host_(host), builder_(builder) {}
  // Channels cast together over `region` (one fused loop); one handle per channel.
  std::vector<IfoResource> cast(const std::vector<Channel>& channels, const IfoRegion& region, float shear_right = 0,
                                float shear_down = 0) {
    std::vector<IfoChannelDesc> descs;
    for (const auto& c : channels) descs.push_back(c.desc());
    IfoCastRequest r{};
    r.struct_size = sizeof(r);
    r.region = region;
    r.shear_right = shear_right;
    r.shear_down = shear_down;
    r.channels = descs.data();
    r.channel_count = uint32_t(descs.size());
    std::vector<IfoResource> out(descs.size(), IFO_RESOURCE_NONE);
    IfoMessage why{};
    check(host_->request_cast(builder_, &r, out.data(), &why), "a ray-cast request", why);
    return out;
  }
  IfoResource cast(const Channel& channel, const IfoRegion& region) { return cast(std::vector<Channel>{channel}, region)[0]; }
  std::vector<IfoResource> add_pass(Pass& pass) {
    IfoPassDesc d = pass.desc();
    std::vector<IfoResource> out(d.output_count, IFO_RESOURCE_NONE);
    IfoMessage why{};
    check(host_->add_pass(builder_, &d, out.data(), &why), "pass " + pass.name(), why);
    return out;
  }
  std::vector<IfoResource> add_pass(Pass&& pass) { return add_pass(pass); }
  void set_output(Output& out) {
    IfoOutputDesc d = out.desc();
    IfoMessage why{};
    check(host_->set_output(builder_, &d, &why), "the mode's output", why);
  }
  void set_output(Output&& out) { set_output(out); }
  void log(int level, const std::string& message) const { host_->log(level, message.c_str()); }

 private:
  // An input refusal stays an input error; the host's reason is the message.
  static void check(IfoStatus status, const std::string& what, const IfoMessage& why) {
    if (status == IFO_OK) return;
    const std::string msg = "the host refused " + what + ": " + (why.text[0] ? why.text : "(no reason given)");
    if (status == IFO_ERROR_INPUT) throw InputError(msg);
    throw std::runtime_error(msg);
  }
  const IfoHostApi* host_;
  IfoPlanBuilder* builder_;
};

class Mode {
 public:
  virtual ~Mode() = default;
  virtual void plan(const IfoFrameInfo& frame, Planner& planner) = 0;
  // The effective parameters as a JSON object.
  virtual std::string describe() const = 0;

  const IfoHostApi* host = nullptr;
  std::string description_cache;
};

namespace detail {

inline void write_error(IfoMessage* err, const char* what) {
  if (!err) return;
  std::snprintf(err->text, sizeof(err->text), "%s", what);
}

// A mode class describes its parameters with `static const char* schema()` returning the JSON
// array of mode_abi.h's params_schema (docs/writing-a-mode.md, "Parameters"); without one the
// table's schema is NULL.
template <class T>
const char* schema_of() {
  if constexpr (requires { T::schema(); }) return T::schema();
  else return nullptr;
}

// The exception firewall of a table entry: `body` returns the entry's status; whatever it throws
// becomes the status and message the host reads (an InputError the user's, anything else internal).
template <class F>
IfoStatus firewall(const char* entry, IfoMessage* err, F&& body) noexcept {
  try {
    return body();
  } catch (const InputError& e) {
    write_error(err, e.what());
    return IFO_ERROR_INPUT;
  } catch (const std::exception& e) {
    write_error(err, e.what());
    return IFO_ERROR_INTERNAL;
  } catch (...) {
    write_error(err, (std::string("unknown exception in mode ") + entry).c_str());
    return IFO_ERROR_INTERNAL;
  }
}

template <class T>
struct Exporter {
  static IfoStatus create(const IfoHostApi* host, const char* params_json, IfoMode** out, IfoMessage* err) {
    return firewall("create", err, [&] {
      if (!host || host->abi_version != IFO_MODE_ABI_VERSION || host->struct_size < sizeof(IfoHostApi)) {
        write_error(err, "host ABI does not match the mode's");
        return IFO_ERROR_INTERNAL;
      }
      Params params(params_json);
      // Owned here until every parameter was accepted: finish() throws on an unknown key.
      auto m = std::make_unique<T>(params);
      m->host = host;
      params.finish();
      *out = reinterpret_cast<IfoMode*>(static_cast<Mode*>(m.release()));
      return IFO_OK;
    });
  }
  static void destroy(IfoMode* mode) noexcept { delete reinterpret_cast<Mode*>(mode); }
  static IfoStatus plan(IfoMode* mode, const IfoFrameInfo* frame, IfoPlanBuilder* builder, IfoMessage* err) {
    return firewall("plan", err, [&] {
      auto* m = reinterpret_cast<Mode*>(mode);
      Planner planner(m->host, builder);
      m->plan(*frame, planner);
      return IFO_OK;
    });
  }
  static const char* describe(IfoMode* mode) noexcept {
    auto* m = reinterpret_cast<Mode*>(mode);
    try {
      m->description_cache = m->describe();
    } catch (...) {
      m->description_cache = "{}";
    }
    return m->description_cache.c_str();
  }
};

}  // namespace detail
}  // namespace interfero::mode

#define IFO_EXPORT_MODE(CLASS, NAME, ID, DESCRIPTION, VERSION)                                            \
  extern "C" IFO_MODE_EXPORT const IfoModeTable* interfero_mode_entry(uint32_t /*host_abi_version*/) {    \
    static const IfoModeTable table = {IFO_MODE_ABI_VERSION,                                              \
                                       sizeof(IfoModeTable),                                              \
                                       NAME,                                                              \
                                       ID,                                                                \
                                       DESCRIPTION,                                                       \
                                       VERSION,                                                           \
                                       &::interfero::mode::detail::Exporter<CLASS>::create,               \
                                       &::interfero::mode::detail::Exporter<CLASS>::destroy,              \
                                       &::interfero::mode::detail::Exporter<CLASS>::plan,                 \
                                       &::interfero::mode::detail::Exporter<CLASS>::describe,             \
                                       ::interfero::mode::detail::schema_of<CLASS>()};                    \
    return &table;                                                                                        \
  }
