#pragma once
/// \file Shared.hpp
/// Shared<T>: an optional value held by shared, immutable storage, copied only on write.
/// Pipeline stages pass images, clouds, grids and plane lists on through it: copying a Shared
/// copies a pointer, so a stage that does not change the cloud hands the same buffer on, and a
/// stage that does change it either builds a new value (assignment) or asks for a private copy
/// (mutate(), which copies only while another holder still shares the value).
/// Reads from several threads are safe; a Shared itself is not written by two threads at once.
#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace rangenav {

template <class T>
class Shared {
public:
  Shared() = default;
  Shared(T value) : p_(std::make_shared<T>(std::move(value))) {}  // NOLINT: implicit like std::optional
  Shared& operator=(T value) {
    p_ = std::make_shared<T>(std::move(value));
    return *this;
  }

  explicit operator bool() const { return p_ != nullptr; }
  bool has_value() const { return p_ != nullptr; }
  const T& operator*() const { return *p_; }
  const T* operator->() const { return p_.get(); }
  void reset() { p_.reset(); }

  /// A value this holder may change: copied first when another holder shares it (copy on write).
  /// Precondition: has_value().
  T& mutate() {
    if (p_.use_count() > 1) p_ = std::make_shared<T>(*p_);
    return *p_;
  }
  /// True if both hold the very same storage (no copy was made between them).
  bool sharesWith(const Shared& other) const { return p_ != nullptr && p_ == other.p_; }

private:
  std::shared_ptr<T> p_;
};

/// A list held the same way; an empty list needs no storage. Reads like a const std::vector.
template <class T>
class SharedList {
public:
  SharedList() = default;
  SharedList(std::vector<T> items) { *this = std::move(items); }  // NOLINT: implicit like a vector
  SharedList& operator=(std::vector<T> items) {
    if (items.empty()) p_.reset();
    else p_ = std::make_shared<const std::vector<T>>(std::move(items));
    return *this;
  }

  std::size_t size() const { return p_ ? p_->size() : 0; }
  bool empty() const { return size() == 0; }
  const T& operator[](std::size_t i) const { return (*p_)[i]; }
  const T* begin() const { return p_ ? p_->data() : nullptr; }
  const T* end() const { return p_ ? p_->data() + p_->size() : nullptr; }
  void clear() { p_.reset(); }
  bool sharesWith(const SharedList& other) const { return p_ != nullptr && p_ == other.p_; }

private:
  std::shared_ptr<const std::vector<T>> p_;
};

}  // namespace rangenav
