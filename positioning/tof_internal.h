// Internal helpers shared by the TOF estimators (not part of the public API; no stability
// promise): reference checks, lag windows, and the envelope-then-carrier peak search of
// tof_xcorr.h (steps a-e), used by xcorr, phase_mvs (through xcorr) and template_xcorr.
#pragma once

#include <string>
#include <vector>

#include "engine/core/signal.h"
#include "positioning/tof_band_correlator.h"
#include "positioning/tof_estimator.h"

namespace upsim::positioning {

// Non-empty, finite, non-zero, at sample_rate_hz (> 0).
bool CheckReference(const Signal& reference, double sample_rate_hz, const char* who, std::string* error);

// A closed interval of lags in samples; empty when lo > hi.
struct LagInterval {
  double lo = 0.0, hi = -1.0;
  bool empty() const { return !(lo <= hi); }
};

// valid intersected with the TOF window, where lag L means TOF = (L + offset) / fs; integer ends.
LagInterval IntersectWindow(const LagInterval& valid, const TofSearchWindow& window, double offset,
                            double fs);

struct CorrelationPeak {
  TofStatus status = TofStatus::kNoPeak;
  double lag = 0.0;           // the result, samples
  double envelope_lag = 0.0;  // refined envelope maximum, samples
  double value = 0.0;         // Re c_a (or |c_a| in envelope mode) at lag
  double envelope_max = 0.0;  // highest envelope value in the window
};

// Steps a-e of tof_xcorr.h on a filter whose Correlate() has run into work.
CorrelationPeak FindCorrelationPeak(const BandMatchedFilter& filter, const BandMatchedFilter::Work& work,
                                    const LagInterval& lags, double earliest_peak, bool use_envelope,
                                    TofRefine refine);

// sqrt(sum x[n]^2) over [start, start + length) clipped to the record.
double SegmentNorm(const std::vector<double>& x, long start, long length);

}  // namespace upsim::positioning
