#pragma once
// What lets an owner of Vulkan objects move as the compiler writes it: a handle (or pointer) that a
// move leaves empty, so the moved-from owner's destructor finds nothing to release, and
// replace(), the move-assignment that releases what the owner held first.
#include <memory>
#include <utility>

namespace interfero::gpu {

template <class T>
class Moved {
 public:
  Moved() = default;
  Moved(T v) : v_(v) {}  // NOLINT: implicit, as the handle it stands for
  Moved(Moved&& o) noexcept : v_(std::exchange(o.v_, T{})) {}
  Moved& operator=(Moved&& o) noexcept {
    v_ = std::exchange(o.v_, T{});
    return *this;
  }
  Moved(const Moved&) = delete;
  Moved& operator=(const Moved&) = delete;
  operator T() const { return v_; }  // NOLINT
  T get() const { return v_; }
  T* out() { return &v_; }  // where a vkCreate* writes the handle

 private:
  T v_{};
};

// `self` releases what it holds (its destructor), then takes `other`'s: the move-assignment of an
// owner whose members are Moved<> or movable (and none const or a reference).
template <class Owner>
Owner& replace(Owner& self, Owner&& other) noexcept {
  if (&self != &other) {
    std::destroy_at(&self);
    std::construct_at(&self, std::move(other));
  }
  return self;
}

}  // namespace interfero::gpu
