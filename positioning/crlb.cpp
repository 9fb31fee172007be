#include "positioning/crlb.h"

#include <cmath>
#include <limits>

#include "engine/core/fft.h"
#include "engine/core/units.h"

namespace upsim::positioning {

CrlbSummary TimeDelayCrlb(const Signal& clean_received, double noise_sigma) {
  CrlbSummary out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto& s = clean_received.samples;
  bool finite = !s.empty() && noise_sigma > 0.0 && std::isfinite(noise_sigma) &&
                clean_received.sample_rate_hz > 0.0 && std::isfinite(clean_received.sample_rate_hz);
  for (double v : s) finite = finite && std::isfinite(v);
  if (!finite) {
    out.two_e_over_n0 = out.rms_frequency_hz = out.rms_bandwidth_hz = out.centre_frequency_hz = nan;
    out.carrier_tof_s = out.envelope_tof_s = nan;
    return out;
  }
  const double energy = clean_received.Energy();
  out.two_e_over_n0 = energy / (noise_sigma * noise_sigma);
  if (!(energy > 0.0)) {
    out.carrier_tof_s = out.envelope_tof_s = inf;
    return out;
  }
  // One-sided power on the DFT grid of the zero-padded signal (w = 1 at DC and Nyquist).
  const int n = NextFastFftSize(static_cast<int>(s.size()));
  RealFft fft(n);
  const std::vector<Complex> spec = fft.Forward(s);
  const double df = clean_received.sample_rate_hz / n;
  double p = 0.0, pf = 0.0, pf2 = 0.0;
  for (int k = 0; k < static_cast<int>(spec.size()); ++k) {
    const double w = (k == 0 || 2 * k == n) ? 1.0 : 2.0;
    const double pk = w * std::norm(spec[k]);
    const double f = k * df;
    p += pk;
    pf += pk * f;
    pf2 += pk * f * f;
  }
  const double fc = pf / p;
  const double beta2 = pf2 / p;
  const double env2 = std::max(0.0, beta2 - fc * fc);
  out.centre_frequency_hz = fc;
  out.rms_frequency_hz = std::sqrt(beta2);
  out.rms_bandwidth_hz = std::sqrt(env2);
  const double root = std::sqrt(out.two_e_over_n0);
  out.carrier_tof_s = 1.0 / (kTwoPi * out.rms_frequency_hz * root);
  out.envelope_tof_s = env2 > 0.0 ? 1.0 / (kTwoPi * out.rms_bandwidth_hz * root) : inf;
  return out;
}

}  // namespace upsim::positioning
