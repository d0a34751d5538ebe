#pragma once
// Resources that names are bound to, pooled by shape (an image's format and size, a buffer's byte
// count), not by name.
//
// The frame graph's resources are names, and some names encode geometry (a lens's pixel rectangle):
// a pool keyed by name would allocate anew for every lens position, forever. Here a name keeps its
// resource while frames use it (a cached pass's output stays where it was written); a name that a
// frame did not use gives its resource back at end_frame(), where another name of the same shape
// may take it; a free resource is freed at once when no bound name has its shape any more (the
// frame size changed: nobody will ask for it), else when nobody took it for `idle_frames` frames.
// So what stays allocated is bounded by what the last two frames used.
//
// Every time a resource is bound to a name it gets a new generation. The graph compares it with
// the generation a pass last wrote (graph::PassDesc::bind_outputs), so a pass whose name now sits
// in a resource another pass wrote runs again instead of handing on stale contents.

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <interfero/core/error.hpp>

namespace interfero::render {

template <class Resource, class Shape>
class ResourcePool {
 public:
  // Makes a resource of a shape, or says why the device would not (its memory).
  using Factory = std::function<Result<Resource>(const Shape&)>;
  using Size = std::function<uint64_t(const Shape&)>;

  struct Binding {
    Resource* resource = nullptr;
    uint64_t generation = 0;
    // The caller's note of what the resource holds (e.g. the graph version a read-back copied);
    // 0 whenever the binding is new.
    uint64_t* tag = nullptr;
  };

  ResourcePool(Factory make, Size bytes, int idle_frames = 1)
      : make_(std::move(make)), bytes_(std::move(bytes)), idle_frames_(idle_frames) {}

  // The resource bound to `name`, bound anew (from the free ones of this shape, or made) when the
  // name has none or one of another shape. Marks the name used this frame. When a resource has to
  // be made and cannot be, the factory's error, and the name is left unbound.
  Result<Binding> bind(const std::string& name, const Shape& shape) {
    if (auto it = bound_.find(name); it != bound_.end()) {
      Slot& s = *it->second;
      if (s.shape == shape) {
        s.last_used = frame_;
        return Binding{&s.resource, s.generation, &s.tag};
      }
      release(s);
      bound_.erase(it);
    }
    Slot* slot = nullptr;
    for (auto& s : slots_)
      if (s->name.empty() && s->shape == shape) {
        slot = s.get();
        break;
      }
    if (!slot) {
      Result<Resource> made = make_(shape);
      if (!made.ok()) return made.error();
      slots_.push_back(std::make_unique<Slot>(Slot{std::move(made).value(), shape}));
      slot = slots_.back().get();
      bytes_live_ += bytes_(shape);
    }
    slot->name = name;
    slot->generation = ++generations_;
    slot->tag = 0;
    slot->last_used = frame_;
    bound_[name] = slot;
    return Binding{&slot->resource, slot->generation, &slot->tag};
  }

  // The resource bound to `name`, or null.
  Resource* find(const std::string& name) {
    auto it = bound_.find(name);
    return it == bound_.end() ? nullptr : &it->second->resource;
  }
  uint64_t generation(const std::string& name) const {
    auto it = bound_.find(name);
    return it == bound_.end() ? 0 : it->second->generation;
  }

  // Ends a frame: names this frame did not use let their resources go; free resources of a shape
  // no bound name has, or idle for more than `idle_frames` frames, are destroyed.
  void end_frame() {
    for (auto it = bound_.begin(); it != bound_.end();) {
      if (it->second->last_used != frame_) {
        release(*it->second);
        it = bound_.erase(it);
      } else {
        ++it;
      }
    }
    std::vector<Shape> bound_shapes;
    for (const auto& [name, slot] : bound_) bound_shapes.push_back(slot->shape);
    auto shape_bound = [&](const Shape& shape) {
      return std::find(bound_shapes.begin(), bound_shapes.end(), shape) != bound_shapes.end();
    };
    std::erase_if(slots_, [&](const std::unique_ptr<Slot>& s) {
      const bool drop = s->name.empty() && (frame_ - s->last_used > uint64_t(idle_frames_) || !shape_bound(s->shape));
      if (drop) bytes_live_ -= bytes_(s->shape);
      return drop;
    });
    ++frame_;
  }

  void clear() {
    bound_.clear();
    slots_.clear();
    bytes_live_ = 0;
  }

  size_t allocated() const { return slots_.size(); }
  size_t bound() const { return bound_.size(); }
  uint64_t bytes() const { return bytes_live_; }

 private:
  struct Slot {
    Resource resource;
    Shape shape;
    std::string name;  // empty: free
    uint64_t generation = 0, tag = 0, last_used = 0;
  };
  static void release(Slot& s) { s.name.clear(); }

  Factory make_;
  Size bytes_;
  int idle_frames_;
  std::vector<std::unique_ptr<Slot>> slots_;  // (stable addresses: bindings point into them)
  std::map<std::string, Slot*> bound_;
  uint64_t frame_ = 0, generations_ = 0, bytes_live_ = 0;
};

}  // namespace interfero::render
