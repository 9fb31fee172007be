#include "waveforms/report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/core/errors.h"
#include "engine/core/fft.h"
#include "engine/core/units.h"

namespace upsim::waveforms {
namespace {

void CheckSignal(const Signal& s, const char* who) {
  if (!(s.sample_rate_hz > 0) || s.samples.size() < 2)
    throw UpsimError(std::string(who) + ": need a signal of >= 2 samples with sample_rate_hz > 0");
}

std::vector<double> Padded(const std::vector<double>& x, int n) {
  std::vector<double> y(n, 0.0);
  std::copy(x.begin(), x.end(), y.begin());
  return y;
}

// Edge of the occupied band between bins k0 (below threshold) and k1 (at or above).
double Crossing(const std::vector<double>& p, int k0, int k1, double threshold) {
  const double denom = p[k1] - p[k0];
  const double frac = denom != 0.0 ? (threshold - p[k0]) / denom : 0.0;
  return k0 + frac * (k1 - k0);
}

}  // namespace

WaveformReport Analyze(const Signal& signal) {
  CheckSignal(signal, "waveforms::Analyze");
  const double fs = signal.sample_rate_hz;
  const int n = static_cast<int>(signal.samples.size());
  if (!(signal.Energy() > 0)) throw UpsimError("waveforms::Analyze: signal has no energy");
  WaveformReport r;
  r.duration_s = n / fs;

  // -20 dB occupied band from a zero-padded energy spectrum (>= 8x, >= 2^16 bins).
  {
    const int len = NextFastFftSize(std::max(8 * n, 1 << 16));
    RealFft fft(len);
    const std::vector<Complex> x = fft.Forward(Padded(signal.samples, len));
    std::vector<double> p(x.size());
    for (size_t k = 0; k < x.size(); ++k) p[k] = std::norm(x[k]);
    const double threshold = *std::max_element(p.begin(), p.end()) / 100.0;
    int lo = 0, hi = static_cast<int>(p.size()) - 1;
    while (p[lo] < threshold) ++lo;
    while (p[hi] < threshold) --hi;
    const double bin_hz = fs / len;
    r.band_low_hz = (lo > 0 ? Crossing(p, lo - 1, lo, threshold) : 0.0) * bin_hz;
    r.band_high_hz = (hi + 1 < static_cast<int>(p.size()) ? Crossing(p, hi + 1, hi, threshold) : hi) * bin_hz;
    r.time_bandwidth = r.duration_s * (r.band_high_hz - r.band_low_hz);
  }

  // Autocorrelation envelope: inverse transform of the one-sided energy
  // spectrum (the analytic autocorrelation), lags 0 .. n-1 (it is symmetric).
  {
    const int len = NextFastFftSize(2 * n);
    RealFft fft(len);
    const std::vector<Complex> x = fft.Forward(Padded(signal.samples, len));
    std::vector<Complex> one_sided(len, Complex(0.0, 0.0));
    one_sided[0] = std::norm(x[0]);
    for (int k = 1; k < static_cast<int>(x.size()); ++k)
      one_sided[k] = (2 * k == len ? 1.0 : 2.0) * std::norm(x[k]);
    ComplexFft cfft(len);
    std::vector<Complex> r_a(len);
    cfft.Inverse(one_sided.data(), r_a.data());
    std::vector<double> env(n);
    for (int i = 0; i < n; ++i) env[i] = std::abs(r_a[i]) / len;
    int edge = 0;
    while (edge + 1 < n && env[edge + 1] < env[edge]) ++edge;
    double side = 0.0;
    for (int i = edge + 1; i < n; ++i) side = std::max(side, env[i]);
    r.autocorr_pslr_db = side > 0 ? AmplitudeToDb(env[0] / side) : std::numeric_limits<double>::infinity();
  }
  return r;
}

double WorstCrossCorrelationDb(const Signal& a, const Signal& b, bool periodic, double max_lag_s) {
  CheckSignal(a, "waveforms::WorstCrossCorrelationDb");
  CheckSignal(b, "waveforms::WorstCrossCorrelationDb");
  if (a.sample_rate_hz != b.sample_rate_hz)
    throw UpsimError("waveforms::WorstCrossCorrelationDb: the two signals have different sample rates");
  const double energy = a.Energy();
  if (!(energy > 0)) throw UpsimError("waveforms::WorstCrossCorrelationDb: signal a has no energy");
  const double fs = a.sample_rate_hz;
  const int na = static_cast<int>(a.samples.size());
  const int nb = static_cast<int>(b.samples.size());
  constexpr double kMinusInf = -std::numeric_limits<double>::infinity();

  // Lags v of c[v] = sum_j b[j] a[j - v] to search, as [v_lo, v_hi].
  int len = 0;
  long v_lo = 0, v_hi = 0;
  if (periodic) {
    len = std::max(na, nb);
    v_lo = 0;
    v_hi = len - 1;
  } else {
    if (max_lag_s < 0) max_lag_s = a.duration_s();
    const long d = std::lround((b.start_s - a.start_s) * fs);
    const long u = std::lround(max_lag_s * fs);
    v_lo = std::max<long>(-u - d, -(na - 1));
    v_hi = std::min<long>(u - d, nb - 1);
    if (v_lo > v_hi) return kMinusInf;  // the two never overlap within the lag window
    len = NextFastFftSize(na + nb - 1);
  }
  RealFft fft(len);
  const std::vector<Complex> fa = fft.Forward(Padded(a.samples, len));
  const std::vector<Complex> fb = fft.Forward(Padded(b.samples, len));
  std::vector<Complex> prod(fa.size());
  for (size_t k = 0; k < fa.size(); ++k) prod[k] = fb[k] * std::conj(fa[k]);
  const std::vector<double> c = fft.InverseScaled(std::move(prod));
  double worst = 0.0;
  for (long v = v_lo; v <= v_hi; ++v) worst = std::max(worst, std::abs(c[((v % len) + len) % len]));
  return worst > 0 ? AmplitudeToDb(worst / energy) : kMinusInf;
}

}  // namespace upsim::waveforms
