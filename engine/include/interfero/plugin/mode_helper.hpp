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
//   planner.add_pass(Pass("tint", shaders::k_tint, shaders::k_tint_name)
//                        .input(dvr).output(out, IFO_FORMAT_RGBA32F).params(p));
class Pass {
 public:
  Pass(std::string name, const char* glsl_source, std::string source_name)
      : name_(std::move(name)), source_(glsl_source), source_name_(std::move(source_name)) {}
  Pass& input(const std::string& resource) {
    inputs_.push_back(resource);
    return *this;
  }
  Pass& output(const std::string& resource, IfoFormat format) {
    outputs_.push_back(resource);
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
  // The C descriptor, valid while this Pass lives.
  IfoPassDesc desc() {
    in_ptrs_.clear();
    out_ptrs_.clear();
    for (const auto& s : inputs_) in_ptrs_.push_back(s.c_str());
    for (const auto& s : outputs_) out_ptrs_.push_back(s.c_str());
    IfoPassDesc d{};
    d.struct_size = sizeof(d);
    d.name = name_.c_str();
    d.glsl_source = source_;
    d.source_name = source_name_.c_str();
    d.inputs = in_ptrs_.data();
    d.input_count = uint32_t(in_ptrs_.size());
    d.outputs = out_ptrs_.data();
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
  std::vector<std::string> inputs_, outputs_;
  std::vector<uint32_t> formats_;
  std::vector<unsigned char> params_;
  std::vector<const char*> in_ptrs_, out_ptrs_;
  uint32_t width_ = 0, height_ = 0;
};

// Describes a mode's image; owns what the C descriptor points at.
//   planner.set_output(Output(color, 0, 2).extra(opd, "opd", unit).scalar(lambda, "wavelength"));
class Output {
 public:
  // `color`: the RGBA32F resource; [lo, hi] its display range (mapped to the PNG's [0, 1]).
  Output(std::string color, float lo, float hi) : color_(std::move(color)), lo_(lo), hi_(hi) {}
  // An R32F resource of the frame's size, written into the EXR as channel `name` in `unit`.
  Output& extra(const std::string& resource, const std::string& name, const std::string& unit) {
    extra_.push_back({resource, name, unit});
    return *this;
  }
  // A 1x1 R32F resource read back as the number `name` (logged and written into the header).
  Output& scalar(const std::string& resource, const std::string& name) {
    scalars_.push_back({resource, name});
    return *this;
  }
  IfoOutputDesc desc() {
    res_.clear(), names_.clear(), units_.clear(), sres_.clear(), snames_.clear();
    for (const auto& e : extra_) res_.push_back(e[0].c_str()), names_.push_back(e[1].c_str()), units_.push_back(e[2].c_str());
    for (const auto& e : scalars_) sres_.push_back(e[0].c_str()), snames_.push_back(e[1].c_str());
    IfoOutputDesc o{};
    o.struct_size = sizeof(o);
    o.color_resource = color_.c_str();
    o.display_lo = lo_;
    o.display_hi = hi_;
    o.extra_resources = res_.data();
    o.extra_channel_names = names_.data();
    o.extra_channel_units = units_.data();
    o.extra_count = uint32_t(res_.size());
    o.scalar_resources = sres_.data();
    o.scalar_names = snames_.data();
    o.scalar_count = uint32_t(sres_.size());
    return o;
  }

 private:
  std::string color_;
  float lo_, hi_;
  std::vector<std::array<std::string, 3>> extra_;
  std::vector<std::array<std::string, 2>> scalars_;
  std::vector<const char*> res_, names_, units_, sres_, snames_;
};

// What a mode sees of the host while planning a frame.
class Planner {
 public:
  Planner(const IfoHostApi* host, IfoPlanBuilder* builder) : host_(host), builder_(builder) {}

  IfoChannelNames request(uint32_t channels, const IfoRegion& region, float shear_right = 0, float shear_down = 0) {
    IfoChannelRequest r{};
    r.struct_size = sizeof(r);
    r.channels = channels;
    r.region = region;
    r.shear_right = shear_right;
    r.shear_down = shear_down;
    IfoChannelNames names{};
    check(host_->request_channels(builder_, &r, &names), "a channel request");
    return names;
  }
  void add_pass(const IfoPassDesc& pass) { check(host_->add_pass(builder_, &pass), std::string("pass ") + pass.name); }
  void add_pass(Pass& pass) { add_pass(pass.desc()); }
  void add_pass(Pass&& pass) { add_pass(pass.desc()); }
  void set_output(const IfoOutputDesc& out) { check(host_->set_output(builder_, &out), "the mode's output"); }
  void set_output(Output& out) { set_output(out.desc()); }
  void set_output(Output&& out) { set_output(out.desc()); }
  void log(int level, const std::string& message) const { host_->log(level, message.c_str()); }

 private:
  // The host logged its reason; an input refusal stays an input error.
  static void check(IfoStatus status, const std::string& what) {
    if (status == IFO_OK) return;
    const std::string msg = "the host refused " + what + " (its reason is in the log)";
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

inline void write_error(IfoError* err, const char* what) {
  if (!err) return;
  std::snprintf(err->message, sizeof(err->message), "%s", what);
}

template <class T>
struct Exporter {
  static IfoStatus create(const IfoHostApi* host, const char* params_json, IfoMode** out, IfoError* err) {
    try {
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
    } catch (const InputError& e) {
      write_error(err, e.what());
      return IFO_ERROR_INPUT;
    } catch (const std::exception& e) {
      write_error(err, e.what());
      return IFO_ERROR_INTERNAL;
    } catch (...) {
      write_error(err, "unknown exception in mode create");
      return IFO_ERROR_INTERNAL;
    }
  }
  static void destroy(IfoMode* mode) noexcept { delete reinterpret_cast<Mode*>(mode); }
  static IfoStatus plan(IfoMode* mode, const IfoFrameInfo* frame, IfoPlanBuilder* builder, IfoError* err) {
    try {
      auto* m = reinterpret_cast<Mode*>(mode);
      Planner planner(m->host, builder);
      m->plan(*frame, planner);
      return IFO_OK;
    } catch (const InputError& e) {
      write_error(err, e.what());
      return IFO_ERROR_INPUT;
    } catch (const std::exception& e) {
      write_error(err, e.what());
      return IFO_ERROR_INTERNAL;
    } catch (...) {
      write_error(err, "unknown exception in mode plan");
      return IFO_ERROR_INTERNAL;
    }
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
                                       &::interfero::mode::detail::Exporter<CLASS>::describe};            \
    return &table;                                                                                        \
  }
