#include "positioning/tof_phase_mvs.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "positioning/tof_band_correlator.h"
#include "positioning/tof_internal.h"

namespace upsim::positioning {

bool PhaseMvsOptions::IsValid(std::string* error) const {
  if (!xcorr.IsValid(error)) return false;
  if (hops.empty()) return Fail(error, "phase_mvs: no hops (the emission is not frequency-hopping)");
  for (const PhaseHop& h : hops) {
    if (!std::isfinite(h.start_s) || h.start_s < 0.0)
      return Fail(error, "phase_mvs: hop start_s must be >= 0");
    if (!(h.duration_s > 0.0) || !std::isfinite(h.duration_s))
      return Fail(error, "phase_mvs: hop duration_s must be > 0");
    if (!(h.frequency_hz > 0.0) || !std::isfinite(h.frequency_hz))
      return Fail(error, "phase_mvs: hop frequency_hz must be > 0");
  }
  if (window_samples < 0) return Fail(error, "phase_mvs: window_samples must be >= 0");
  if (!(min_coherence >= 0.0 && min_coherence <= 1.0))
    return Fail(error, "phase_mvs: min_coherence must be in [0, 1]");
  return true;
}

namespace {
struct HopSamples {
  long a, b;
};
HopSamples HopRange(const PhaseHop& h, double fs) {
  const long a = static_cast<long>(std::ceil(h.start_s * fs - 1e-9));
  const long b = static_cast<long>(std::ceil((h.start_s + h.duration_s) * fs - 1e-9)) - 1;
  return {a, b};
}
}  // namespace

bool PhaseMvsTofEstimator::IsValidSetup(const Signal& reference, const PhaseMvsOptions& options,
                                        int record_samples, double sample_rate_hz, std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!XcorrTofEstimator::IsValidSetup(reference, options.xcorr, record_samples, sample_rate_hz, error))
    return false;
  const long nref = static_cast<long>(reference.samples.size());
  for (const PhaseHop& h : options.hops) {
    const HopSamples r = HopRange(h, sample_rate_hz);
    if (r.a < 0 || r.b >= nref) return Fail(error, "phase_mvs: a hop lies outside the reference");
    if (r.b - r.a + 1 < 2) return Fail(error, "phase_mvs: a hop is shorter than two samples");
    if (h.frequency_hz >= 0.5 * sample_rate_hz)
      return Fail(error, "phase_mvs: a hop frequency is at or above fs/2");
  }
  if (options.window_samples > record_samples)
    return Fail(error, "phase_mvs: window_samples is larger than the record");
  return true;
}

PhaseMvsTofEstimator::PhaseMvsTofEstimator(const Signal& reference, const PhaseMvsOptions& options,
                                           int record_samples, double sample_rate_hz)
    : options_(options) {
  std::string error;
  if (!IsValidSetup(reference, options, record_samples, sample_rate_hz, &error)) throw UpsimError(error);
  reference_start_s_ = reference.start_s;
  record_samples_ = record_samples;
  sample_rate_hz_ = sample_rate_hz;
  coarse_ = std::make_unique<XcorrTofEstimator>(reference, options.xcorr, record_samples, sample_rate_hz);
  for (const PhaseHop& h : options.hops) {
    const HopSamples r = HopRange(h, sample_rate_hz);
    Hop hop;
    hop.offset = static_cast<int>(r.a);
    hop.length = static_cast<int>(r.b - r.a + 1);
    hop.omega = kTwoPi * h.frequency_hz / sample_rate_hz;
    Complex x = 0.0;
    for (int n = 0; n < hop.length; ++n)
      x += reference.samples[hop.offset + n] * std::polar(1.0, -hop.omega * n);
    hop.x = x;
    hops_.push_back(hop);
  }
}

PhaseMvsTofEstimator::~PhaseMvsTofEstimator() = default;

TofEstimate PhaseMvsTofEstimator::Estimate(const Signal& record) const {
  const TofEstimate coarse = coarse_->Estimate(record);
  if (coarse.status == TofStatus::kInvalidInput || coarse.status == TofStatus::kNoPeak ||
      !std::isfinite(coarse.tof_s))
    return coarse;
  TofEstimate e = EstimateFrom(record, coarse.tof_s);
  if (coarse.status != TofStatus::kOk && e.status == TofStatus::kOk) e.status = coarse.status;
  return e;
}

TofEstimate PhaseMvsTofEstimator::EstimateFrom(const Signal& record, double coarse_tof_s) const {
  TofEstimate out;
  if (!IsUsableRecord(record, record_samples_, sample_rate_hz_, nullptr) || !std::isfinite(coarse_tof_s))
    return out;
  const double fs = sample_rate_hz_;
  const double offset = (record.start_s - reference_start_s_) * fs;  // TOF = (lag + offset) / fs
  const long l_cross = std::lround(coarse_tof_s * fs - offset);
  const int w = options_.window_samples;
  long l_min = l_cross - w / 2, l_max = l_cross + (w - w / 2);
  // Candidates whose every hop window lies inside the record.
  for (const Hop& h : hops_) {
    l_min = std::max(l_min, static_cast<long>(-h.offset));
    l_max = std::min(l_max, static_cast<long>(record_samples_ - h.offset - h.length));
  }
  if (l_min > l_max) {
    out.status = TofStatus::kOutOfRange;
    return out;
  }
  const int count = static_cast<int>(l_max - l_min + 1);
  PooledBuffer<double> sum(count), sum2(count);
  std::fill(sum.begin(), sum.end(), 0.0);
  std::fill(sum2.begin(), sum2.end(), 0.0);
  PooledBuffer<Complex> prefix;
  const double* y = record.samples.data();
  for (const Hop& h : hops_) {
    // Running sum of y[n] exp(-j w n) over n in [l_min + a, l_max + a + L).
    const long n0 = l_min + h.offset;
    const long n1 = l_max + h.offset + h.length;
    prefix.Resize(n1 - n0 + 1);
    prefix[0] = 0.0;
    const Complex step = std::polar(1.0, -h.omega);
    Complex ph = std::polar(1.0, -std::fmod(h.omega * n0, kTwoPi));
    Complex acc = 0.0;
    for (long n = n0; n < n1; ++n) {
      acc += y[n] * ph;
      ph = Mul(ph, step);
      prefix[n - n0 + 1] = acc;
      if (((n - n0) & 1023) == 1023) ph = std::polar(1.0, -std::fmod(h.omega * (n + 1), kTwoPi));
    }
    // Y_m(l) = exp(j w (l + a)) (P[l - l_min + L] - P[l - l_min]); G = X conj(Y).
    // conj(Y) = exp(-j w (l + a)) conj(P diff): the rotation advances by exp(-j w) per candidate.
    Complex rot = h.x * std::polar(1.0, -std::fmod(h.omega * (l_min + h.offset), kTwoPi));
    const Complex rot_step = std::polar(1.0, -h.omega);
    const double inv_omega = 1.0 / h.omega;
    for (int i = 0; i < count; ++i) {
      const Complex g = MulConj(rot, prefix[i + h.length] - prefix[i]);
      rot = Mul(rot, rot_step);
      if ((i & 255) == 255)  // re-seed against drift
        rot = h.x * std::polar(1.0, -std::fmod(h.omega * (l_min + i + 1 + h.offset), kTwoPi));
      const double d = std::atan2(g.imag(), g.real()) * inv_omega;  // residual delay, samples
      sum[i] += d;
      sum2[i] += d * d;
    }
  }
  const double m = static_cast<double>(hops_.size());
  int best = 0;
  double best_v = std::numeric_limits<double>::infinity();
  for (int i = 0; i < count; ++i) {
    const double mean = sum[i] / m;
    const double v = std::max(0.0, sum2[i] / m - mean * mean);  // eq. 14 (time units)
    if (v < best_v) {
      best_v = v;
      best = i;
    }
  }
  const long l = l_min + best;
  const double dtau = sum[best] / m;
  // Hop coherence of the winner (recomputed directly: M single-bin DFTs).
  Complex coh = 0.0;
  for (const Hop& h : hops_) {
    Complex s = 0.0, ph = 1.0;
    const Complex step = std::polar(1.0, -h.omega);
    for (int n = 0; n < h.length; ++n) {
      s += y[l + h.offset + n] * ph;
      ph = Mul(ph, step);
    }
    const Complex g = MulConj(h.x, s);
    const double d = std::atan2(g.imag(), g.real()) / h.omega;
    coh += std::polar(1.0, h.omega * (d - dtau));
  }
  out.quality = std::abs(coh) / m;
  out.tof_s = (l + dtau + offset) / fs;
  out.status = out.quality < options_.min_coherence ? TofStatus::kAmbiguous : TofStatus::kOk;
  return out;
}

}  // namespace upsim::positioning
