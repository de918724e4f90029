#include "identify/common/diagnostics.hpp"

#include <cassert>

namespace identify {

std::string Diagnostic::ToString() const {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
  }
  switch (severity) {
    case Severity::kError: out += "error: "; break;
    case Severity::kWarning: out += "warning: "; break;
    case Severity::kNote: out += "note: "; break;
  }
  if (!field.empty()) out += "field '" + field + "': ";
  out += message;
  return out;
}

bool Diagnostics::has_errors() const { return num_errors() > 0; }

int Diagnostics::num_errors() const {
  int n = 0;
  for (const auto& d : items_) n += d.severity == Severity::kError;
  return n;
}

const Diagnostic& Diagnostics::first_error() const {
  for (const auto& d : items_)
    if (d.severity == Severity::kError) return d;
  assert(false && "first_error() requires has_errors()");
  return items_.front();
}

void Diagnostics::Append(const Diagnostics& other) {
  items_.insert(items_.end(), other.items_.begin(), other.items_.end());
}

std::string Diagnostics::ToString() const {
  std::string out;
  for (const auto& d : items_) out += d.ToString() + "\n";
  return out;
}

static std::string FirstErrorText(const Diagnostics& d) {
  return d.has_errors() ? d.first_error().ToString() : std::string("invalid input");
}

InputError::InputError(Diagnostics diagnostics)
    : std::runtime_error(FirstErrorText(diagnostics)), diagnostics_(std::move(diagnostics)) {}

InputError::InputError(std::string file, int line, std::string field, std::string message)
    : InputError([&] {
        Diagnostics d;
        d.Error(std::move(file), line, std::move(field), std::move(message));
        return d;
      }()) {}

IoError::IoError(Diagnostics diagnostics)
    : std::runtime_error(FirstErrorText(diagnostics)), diagnostics_(std::move(diagnostics)) {}

IoError::IoError(std::string file, std::string message)
    : IoError([&] {
        Diagnostics d;
        d.Error(std::move(file), 0, "", std::move(message));
        return d;
      }()) {}

}  // namespace identify
