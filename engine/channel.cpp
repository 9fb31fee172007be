#include "engine/channel.h"

#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace upsim::engine {

double NoiseSigmaForSnr(const Signal& clean, double snr_db, int begin, int end) {
  const int n = static_cast<int>(clean.samples.size());
  if (end < 0 || end > n) end = n;
  begin = std::clamp(begin, 0, n);
  if (end <= begin) return 0.0;
  double e = 0.0;
  for (int i = begin; i < end; ++i) e += clean.samples[i] * clean.samples[i];
  return std::sqrt(e / (end - begin) / DbToPower(snr_db));
}

void AddWhiteNoise(double sigma, RngStream* stream, Signal* record) {
  if (sigma <= 0.0) return;
  for (double& x : record->samples) x += sigma * stream->Normal();
}

bool RandomEchoOptions::IsValid(std::string* error) const {
  if (count < 0) return Fail(error, "count must be >= 0");
  if (!(reflection >= 0.0 && reflection <= 1.0)) return Fail(error, "reflection must be in [0, 1]");
  if (!(std::isfinite(min_separation_s) && min_separation_s > 0))
    return Fail(error, "min_separation_s must be finite and > 0");
  if (!(std::isfinite(max_excess_delay_s) && max_excess_delay_s > 0))
    return Fail(error, "max_excess_delay_s must be finite and > 0");
  if (count * min_separation_s > max_excess_delay_s)
    return Fail(error, "count * min_separation_s exceeds max_excess_delay_s: the echoes cannot fit");
  return true;
}

std::vector<double> DrawEchoDelays(const RandomEchoOptions& o, RngStream* stream) {
  std::vector<double> kept;
  kept.reserve(o.count);
  auto fits = [&](double t) {
    if (t < o.min_separation_s) return false;  // from the direct path at 0
    for (double k : kept)
      if (std::abs(t - k) < o.min_separation_s) return false;
    return true;
  };
  for (int e = 0; e < o.count; ++e) {
    bool placed = false;
    for (int attempt = 0; attempt < 1000 && !placed; ++attempt) {
      const double t = stream->Uniform(o.min_separation_s, o.max_excess_delay_s);
      if (fits(t)) {
        kept.push_back(t);
        placed = true;
      }
    }
    if (!placed) {
      // Deterministic fallback: the middle of the widest gap (the end counts as a boundary).
      std::vector<double> b = kept;
      b.push_back(0.0);
      b.push_back(o.max_excess_delay_s + o.min_separation_s);
      std::sort(b.begin(), b.end());
      double best = -1, at = o.min_separation_s;
      for (size_t i = 1; i < b.size(); ++i)
        if (b[i] - b[i - 1] > best) {
          best = b[i] - b[i - 1];
          at = 0.5 * (b[i] + b[i - 1]);
        }
      kept.push_back(std::clamp(at, o.min_separation_s, o.max_excess_delay_s));
    }
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

}  // namespace upsim::engine
