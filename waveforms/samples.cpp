#include "waveforms/samples.h"

#include <cmath>
#include <cstdlib>
#include <fstream>

namespace upsim::waveforms {

bool ReadSamplesText(const std::string& path, std::vector<double>* out, std::string* error) {
  out->clear();
  auto fail = [&](const std::string& message) {
    out->clear();
    if (error) *error = message;
    return false;
  };
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open the samples file");
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const size_t first = line.find_first_not_of(" \t\r\f\v");
    if (first == std::string::npos) continue;
    const size_t last = line.find_last_not_of(" \t\r\f\v");
    const std::string text = line.substr(first, last - first + 1);
    const char* begin = text.c_str();
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    const std::string where = path + ":" + std::to_string(line_no) + ": '" + text + "' ";
    if (end == begin || *end != '\0') return fail(where + "is not a number (one sample per line)");
    // Overflow gives inf (refused); underflow (ERANGE with a tiny value) is accepted.
    if (!std::isfinite(v)) return fail(where + "is not a finite number");
    out->push_back(v);
  }
  if (in.bad()) return fail(path + ": read error");
  if (out->empty()) return fail(path + ": no samples in the file");
  return true;
}

}  // namespace upsim::waveforms
