// The Cramer-Rao lower bound on time delay, for a known received signal in white noise.
//
// Continuous form (known signal s(t), white Gaussian noise of two-sided density N0/2):
//   sigma_tau >= 1 / (2 pi beta sqrt(2E/N0)),   beta^2 = int f^2 |S(f)|^2 df / int |S(f)|^2 df.
// Discrete form used here (samples s[n] at fs, i.i.d. noise of standard deviation sigma, i.e.
// white up to fs/2):
//   var(tau) >= sigma^2 / sum_n (d s[n] / d tau)^2,     2E/N0 = sum_n s[n]^2 / sigma^2,
// and sum_n (ds/dt)^2 = (2 pi)^2 beta^2 sum_n s[n]^2 with beta^2 the power-weighted mean of f^2
// over the DFT bins of s (one-sided, f in [0, fs/2]; the derivative is spectral, i.e. of the
// band-limited interpolant), so both forms agree.
//   * Carrier form: beta = rms_frequency_hz (about 0 Hz; for a band-pass signal
//     beta^2 = f_c^2 + beta_env^2): the bound of an estimator that exploits the carrier phase.
//   * Envelope form: beta_env = rms_bandwidth_hz, the RMS width of |S|^2 about its power-weighted
//     mean frequency f_c (one-sided): the bound when carrier phase is not exploited.
// Example (physics.md): a 35-45 kHz, 5 ms linear chirp at 1 MHz with 2E/N0 = 5000 gives
// carrier 56 ns (beta^2 = 40^2 + 10^2/12 kHz^2) and envelope 0.78 us (beta_env = B / sqrt(12)).
// Hard on/off edges spread energy far out of band and inflate beta (especially beta_env):
// compute the bound from the actual, transducer-filtered received signal. As range (pulse-echo
// or one-way) multiply by the speed of sound (and halve for pulse-echo distance).
#pragma once

#include "engine/core/signal.h"

namespace upsim::positioning {

struct CrlbSummary {
  double two_e_over_n0 = 0.0;        // sum s^2 / sigma^2 (dimensionless)
  double rms_frequency_hz = 0.0;     // beta, carrier form
  double rms_bandwidth_hz = 0.0;     // beta_env, RMS width about the centre, envelope form
  double centre_frequency_hz = 0.0;  // power-weighted mean frequency f_c
  double carrier_tof_s = 0.0;        // 1 / (2 pi beta sqrt(2E/N0)), standard deviation in seconds
  double envelope_tof_s = 0.0;       // 1 / (2 pi beta_env sqrt(2E/N0))
};

// clean_received: the noise-free received signal (any start_s); noise_sigma > 0: standard
// deviation of the white noise per sample. Returns zeros/infinities for a zero signal
// (carrier_tof_s = envelope_tof_s = +inf) and NaNs for bad input (empty, sigma <= 0, NaN).
CrlbSummary TimeDelayCrlb(const Signal& clean_received, double noise_sigma);

}  // namespace upsim::positioning
