// Result<T> and Status: the one error style of Flame Studio's device and file boundaries.
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace flame {

/// An error as a user reads it: one line naming the file, option or device at fault.
struct Error {
  std::string message;
};

/// Make an Error from a message (lets `return fail("...")` read naturally in any Result function).
inline Error fail(std::string message) { return Error{std::move(message)}; }

/// A value or an Error. Functions at a device or file boundary return this instead of throwing;
/// `assert` is kept for internal bugs. Inspired by std::expected (C++23).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(v_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const std::string& error() const {
    assert(!ok());
    return std::get<1>(v_).message;
  }
  Error takeError() && {
    assert(!ok());
    return std::get<1>(std::move(v_));
  }

 private:
  std::variant<T, Error> v_;
};

/// Success or an Error, for operations that return nothing.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error.message)), failed_(true) {}  // NOLINT
  static Status success() { return {}; }

  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const std::string& error() const { return error_; }

 private:
  std::string error_;
  bool failed_ = false;
};

}  // namespace flame

/// Propagate an error from an expression yielding a Status or Result: `FLAME_TRY(writer.open(p));`.
#define FLAME_TRY(expr)                                                            \
  do {                                                                             \
    auto&& flame_try_result_ = (expr);                                             \
    if (!flame_try_result_.ok()) return ::flame::Error{flame_try_result_.error()}; \
  } while (false)
