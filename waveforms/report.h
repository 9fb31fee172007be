// Measured figures of an emitted waveform and of a pair of them.
//
// Analyze() measures a synthesised Signal (it knows nothing of its spec):
//   duration_s        N / fs.
//   band_low_hz/high  the -20 dB occupied band: the lowest and highest
//                     frequency at which the energy spectrum |X(f)|^2 (zero-padded
//                     FFT, >= 8x oversampled and >= 2^16 points) reaches 1/100 of its peak, edges
//                     interpolated linearly (in power) between bins. Outermost
//                     crossings: a notch inside the band does not split it.
//   time_bandwidth    duration_s * (band_high_hz - band_low_hz).
//   autocorr_pslr_db  peak-to-sidelobe ratio of the aperiodic autocorrelation
//                     ENVELOPE (magnitude of the analytic autocorrelation, i.e.
//                     the carrier removed), in dB (20 log10, positive): the main
//                     lobe runs from the peak out to the first local minimum of
//                     the envelope on each side; the sidelobe is the largest
//                     envelope value beyond. A rectangular linear chirp with large
//                     TB gives about 13.3 dB (sinc); an M-member orthogonal chirp
//                     (repeated M times) gives 20 log10(M / (M - 1)), its
//                     repetition peaks (3.5 dB for M = 3), as Khyam's Fig. 3 shows.
//                     +infinity when the envelope never rises again (a tone
//                     burst's triangle-like autocorrelation has no sidelobe).
//
// WorstCrossCorrelationDb(a, b, periodic): the largest |cross-correlation|
// of a with b, in dB (20 log10) relative to a's autocorrelation peak (its
// energy sum a^2); -infinity when there is no overlap at all. Both signals must
// share one sample rate.
//   periodic = true:  circular cross-correlation over every lag, period
//                     L = max(size a, size b) (the shorter zero-padded): what a
//                     receiver correlating over one full period sees (the
//                     measure under which orthogonal chirps are orthogonal).
//                     start_s does not matter (every circular lag is searched).
//   periodic = false: linear cross-correlation on the common time axis: b at
//                     its start_s, a's template shifted by u, for every lag
//                     |u| <= max_lag_s around the scheduled alignment (u = 0:
//                     both at their start_s; start_s difference rounded to whole
//                     samples). This is the interference b leaves in a's matched
//                     filter near a's own peak when the two paths differ by at
//                     most max_lag_s. Default max_lag_s = a's duration: TDM
//                     slots separated by more than that never meet (-inf),
//                     simultaneous identical waveforms give 0 dB.
#pragma once

#include "engine/core/signal.h"

namespace upsim::waveforms {

struct WaveformReport {
  double duration_s = 0.0;
  double band_low_hz = 0.0;  // -20 dB occupied band
  double band_high_hz = 0.0;
  double time_bandwidth = 0.0;
  double autocorr_pslr_db = 0.0;
};

// Precondition: signal has >= 2 samples, sample_rate_hz > 0 and non-zero energy
// (UpsimError otherwise).
WaveformReport Analyze(const Signal& signal);

// See the header comment. max_lag_s < 0 means a.duration_s().
double WorstCrossCorrelationDb(const Signal& a, const Signal& b, bool periodic, double max_lag_s = -1.0);

}  // namespace upsim::waveforms
