#include "engine/diagnostics.h"

#include <algorithm>
#include <utility>

namespace upsim::engine {

std::string Diagnostic::Format() const {
  std::string s = file;
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  s += ":";
  if (!key_path.empty()) {
    s += " " + key_path;
    if (!value.empty()) s += " = " + value;
    s += ":";
  }
  s += " " + rule;
  return s;
}

void Diagnostics::Error(Diagnostic diagnostic) { errors_.push_back(std::move(diagnostic)); }

void Diagnostics::Error(const std::string& file, int line, const std::string& key_path,
                        const std::string& value, const std::string& rule) {
  errors_.push_back(Diagnostic{file, line, key_path, value, rule});
}

void Diagnostics::Merge(const Diagnostics& other) {
  for (const Diagnostic& d : other.errors_) {
    const std::string text = d.Format();
    bool seen = false;
    for (const Diagnostic& mine : errors_) {
      if (mine.Format() == text) {
        seen = true;
        break;
      }
    }
    if (!seen) errors_.push_back(d);
  }
}

void Diagnostics::SortByLine() {
  std::stable_sort(errors_.begin(), errors_.end(),
                   [](const Diagnostic& a, const Diagnostic& b) { return a.line < b.line; });
}

std::string Diagnostics::Format() const {
  std::string s;
  for (const Diagnostic& d : errors_) s += d.Format() + "\n";
  return s;
}

bool Diagnostics::Contains(const std::string& text) const {
  for (const Diagnostic& d : errors_) {
    if (d.Format().find(text) != std::string::npos) return true;
  }
  return false;
}

}  // namespace upsim::engine
