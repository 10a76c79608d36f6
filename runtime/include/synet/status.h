// Errors as values. Every fallible call across a SyNeT-RT API boundary returns a
// Status or an Expected<T>; the runtime never throws and never aborts on bad
// model or input data.
//
// A default-constructed Status is OK and owns no heap memory, so the success
// path of Session::run() allocates nothing. Error statuses carry a message
// meant for a person: what went wrong, where, and what to do about it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace synet {

enum class StatusCode : uint8_t {
  kOk = 0,
  kInvalidArgument,     // the caller passed something wrong (name, shape, size)
  kInvalidModel,        // the model or deploy file is malformed or inconsistent
  kUnsupported,         // valid, but an op/attribute/dtype we do not implement
  kArenaTooSmall,       // a caller-supplied arena is smaller than required
  kUnsupportedHardware, // the requested kernel set needs a CPU feature we lack
  kIoError,             // a file could not be opened, read or written
  kRuntimeError,        // a data-driven failure inside run() (e.g. index range)
  kInternal,            // a bug in SyNeT-RT
};

const char* status_code_name(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return ok(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "invalid model: tensor 12 'conv1.weight': data offset 0x... past end of file"
  std::string to_string() const;

  // Prepends context ("node 'Conv_3': ") to an error; no-op on OK.
  Status with_context(std::string_view context) &&;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

// Convenience constructors; `msg` is built by the caller (e.g. with fmt()).
inline Status InvalidArgument(std::string msg) { return {StatusCode::kInvalidArgument, std::move(msg)}; }
inline Status InvalidModel(std::string msg) { return {StatusCode::kInvalidModel, std::move(msg)}; }
inline Status Unsupported(std::string msg) { return {StatusCode::kUnsupported, std::move(msg)}; }
inline Status IoError(std::string msg) { return {StatusCode::kIoError, std::move(msg)}; }
inline Status RuntimeError(std::string msg) { return {StatusCode::kRuntimeError, std::move(msg)}; }
inline Status Internal(std::string msg) { return {StatusCode::kInternal, std::move(msg)}; }

// Either a value or an error Status (never an OK Status).
template <class T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Expected(Status status) : v_(std::move(status)) {  // NOLINT
    if (std::get<Status>(v_).ok()) v_ = Status(StatusCode::kInternal, "Expected built from an OK Status");
  }

  bool ok() const { return std::holds_alternative<T>(v_); }
  explicit operator bool() const { return ok(); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace synet

// Early return on error, inside functions returning Status or Expected<T>.
#define SYNET_RETURN_IF_ERROR(expr)            \
  do {                                         \
    ::synet::Status synet_status_ = (expr);    \
    if (!synet_status_.ok()) return synet_status_; \
  } while (0)

#define SYNET_CONCAT_INNER_(a, b) a##b
#define SYNET_CONCAT_(a, b) SYNET_CONCAT_INNER_(a, b)
// SYNET_ASSIGN_OR_RETURN(auto x, make_x());
#define SYNET_ASSIGN_OR_RETURN(lhs, expr) \
  SYNET_ASSIGN_OR_RETURN_IMPL_(SYNET_CONCAT_(synet_expected_, __LINE__), lhs, expr)
#define SYNET_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                 \
  if (!tmp.ok()) return tmp.status();                \
  lhs = std::move(tmp).value()
