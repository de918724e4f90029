// The one error rule of the tool, in src/ and for its library users:
//
//  * Bad input is a value, never a crash. Readers of files and validators of options report a
//    malformed file, a missing field, an impossible value or a bad option as Diagnostics (file,
//    line, field, what was expected) and return an empty optional (a validator: a problem text).
//    Only the command line turns findings into an InputError: directly, or through ValueOrThrow
//    and the `...OrThrow` and `ReadFileToString` forms built on it (for the command line, tests
//    and scripts). Exit status 2 (kExitBadInput, cli/cli.hpp).
//  * A computation whose numerical outcome cannot be trusted (no convergence, a singular matrix,
//    poles that fail) throws NumericalError, unless its result says so itself (FitResult::ok).
//    Exit status 1.
//  * A failure to write an output (a read-only or missing folder, a full disk, a folder where the
//    file should be) is an IoError naming the path and the system's reason; the previous file, if
//    any, is left as it was. Exit status 3.
//  * A violated precondition of a library call by the program itself is a logic error (an assert,
//    std::logic_error): a bug, reported as an internal error with exit status 1.
//
// The command line's single catch (cli/cli.cpp) maps each to its status and, with --json, to one
// {"error": {"file", "line", "field", "message"}} object.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace identify {

enum class Severity { kError, kWarning, kNote };

/// One finding about an input: where (file, line or JSON path) and what was expected.
struct Diagnostic {
  Severity severity = Severity::kError;
  std::string file;     ///< path of the input as the user gave it; empty if not a file
  int line = 0;         ///< 1-based line number; 0 if the finding has no line
  std::string field;    ///< JSON path (`dofs[2].axis`) or column name (`Hxx_im`); may be empty
  std::string message;  ///< what is wrong and what was expected

  /// Compiler style: `models/m.json: error: field 'dofs[2].axis': axis has zero length`.
  std::string ToString() const;
};

/// Collects the findings of one reading or checking pass.
class Diagnostics {
 public:
  void Add(Diagnostic d) { items_.push_back(std::move(d)); }
  void Error(std::string file, int line, std::string field, std::string message) {
    items_.push_back({Severity::kError, std::move(file), line, std::move(field), std::move(message)});
  }
  void Warning(std::string file, int line, std::string field, std::string message) {
    items_.push_back({Severity::kWarning, std::move(file), line, std::move(field), std::move(message)});
  }
  void Note(std::string file, int line, std::string field, std::string message) {
    items_.push_back({Severity::kNote, std::move(file), line, std::move(field), std::move(message)});
  }
  bool has_errors() const;
  int num_errors() const;
  const std::vector<Diagnostic>& items() const { return items_; }
  /// A finding already added, to complete its message with what was learnt later.
  Diagnostic& mutable_item(size_t i) { return items_[i]; }
  /// First error, for the one-line JSON error object; requires has_errors().
  const Diagnostic& first_error() const;
  void Append(const Diagnostics& other);
  std::string ToString() const;  ///< one line per finding

 private:
  std::vector<Diagnostic> items_;
};

/// Bad-input findings on their way to the command line's single catch, which prints them and
/// exits with status 2. Thrown only by the command-line layer and by `ValueOrThrow` (and the
/// forms built on it): the library reports bad input as Diagnostics.
class InputError : public std::runtime_error {
 public:
  explicit InputError(Diagnostics diagnostics);
  InputError(std::string file, int line, std::string field, std::string message);
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  Diagnostics diagnostics_;
};

/// A numerical outcome the tool cannot turn into an answer (no convergence, singular matrix);
/// exit status 1.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output that could not be written: one error naming the path (`file`) and the system's
/// reason; exit status 3. Thrown by the atomic writes (common/atomic_file.hpp) and the writers
/// built on them.
class IoError : public std::runtime_error {
 public:
  IoError(std::string file, std::string message);
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  explicit IoError(Diagnostics diagnostics);
  Diagnostics diagnostics_;
};

/// Unwraps a reader's result, or throws the collected findings as an InputError.
template <typename T>
T ValueOrThrow(std::optional<T> value, const Diagnostics& diagnostics) {
  if (!value || diagnostics.has_errors()) throw InputError(diagnostics);
  return std::move(*value);
}

}  // namespace identify
