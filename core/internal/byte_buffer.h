#pragma once
// A vector whose growth leaves the new elements uninitialised (default-initialised), for scratch
// buffers that are resized up to a bound, filled, then cut to what was written: std::vector
// value-initialises, so every file's resize from its last size back up to the bound was a
// memset (4.5 MB a compressed PCD view, 1.4 % of `cylpose render`'s cycles; session 32).
// Internal to cylpose's libraries.

#include <memory>
#include <utility>
#include <vector>

namespace cylpose {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() noexcept = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}  // NOLINT: as std::allocator
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <class T>
using UninitializedVector = std::vector<T, DefaultInitAllocator<T>>;

}  // namespace cylpose
