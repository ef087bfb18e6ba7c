#pragma once
#include <stdexcept>
#include <string>

namespace cutcell {

// Exit codes of the CLI, one per kind of failure (see README "Exit codes").
enum class ErrorKind { Usage = 1, BadInput = 2, Geometry = 3, Internal = 4 };

// Every failure the user can cause is reported as an Error with a one-line message that says what,
// where (file, triangle, cell) and, where possible, what to do.
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  ErrorKind kind() const { return kind_; }

 private:
  ErrorKind kind_;
};

[[noreturn]] inline void fail(ErrorKind kind, const std::string& message) { throw Error(kind, message); }

}  // namespace cutcell
