#pragma once
// Two error channels (STYLE.md §5): IFO_CHECK for contract violations inside the engine,
// Result<T> for what the user or the environment can get wrong (files, scenes, plugins, devices).

#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include <fmt/format.h>

namespace interfero {

// What went wrong, worded for the one `error:` line the user sees.
enum class ErrorKind {
  Input,     // bad input or arguments: exit code 1
  Internal,  // a bug or an environment failure (device lost, out of memory): exit code 2
};

struct Error {
  ErrorKind kind = ErrorKind::Input;
  std::string message;
};

inline Error input_error(std::string message) { return {ErrorKind::Input, std::move(message)}; }
inline Error internal_error(std::string message) { return {ErrorKind::Internal, std::move(message)}; }

// Thrown by IFO_CHECK (a contract violation: a bug) and by Result::take() (tests, and values checked
// before); never for what the user or the device gets wrong. The tool's top level turns it into the
// same one-line error and exit code.
class Failure : public std::runtime_error {
 public:
  explicit Failure(Error e) : std::runtime_error(e.message), error_(std::move(e)) {}
  const Error& error() const { return error_; }

 private:
  Error error_;
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& value() const& { return std::get<0>(v_); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const Error& error() const { return std::get<1>(v_); }
  // Unwraps or throws Failure: for call sites that have no way to recover.
  T take() && {
    if (!ok()) throw Failure(error());
    return std::get<0>(std::move(v_));
  }

 private:
  std::variant<T, Error> v_;
};

struct Ok {};
using Status = Result<Ok>;

// (File and line, not std::source_location: clang 14 cannot build libstdc++ 12's.)
[[noreturn]] void check_failed(const char* expr, const std::string& message, const char* file, int line);

}  // namespace interfero

// Contract violation: a bug in Interfero, never a user error.
#define IFO_CHECK(cond, ...)                                                                            \
  do {                                                                                                   \
    if (!(cond)) ::interfero::check_failed(#cond, ::fmt::format(__VA_ARGS__), __FILE__, __LINE__); \
  } while (0)

// Propagate an error from an expression returning Result<...>.
#define IFO_TRY(var, expr)                         \
  auto var##_result = (expr);                      \
  if (!var##_result.ok()) return var##_result.error(); \
  auto var = std::move(var##_result).value()

#define IFO_TRY_STATUS(expr)                \
  do {                                      \
    auto ifo_status_ = (expr);              \
    if (!ifo_status_.ok()) return ifo_status_.error(); \
  } while (0)
