#include "positioning/tof_xcorr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/fft.h"
#include "engine/core/units.h"
#include "positioning/tof_internal.h"

namespace upsim::positioning {

bool XcorrOptions::IsValid(std::string* error) const {
  if (!window.IsValid(error)) return false;
  if (!IsKnownTofRefine(refine)) return Fail(error, "xcorr: unknown refine");
  if (!(earliest_peak >= 0.0 && earliest_peak <= 1.0))
    return Fail(error, "xcorr: earliest_peak must be in [0, 1]");
  if (!(min_quality >= -1.0 && min_quality <= 1.0))
    return Fail(error, "xcorr: min_quality must be in [-1, 1]");
  if (!(band_loss >= 0.0 && band_loss <= 0.1)) return Fail(error, "xcorr: band_loss must be in [0, 0.1]");
  if (fft_size < 0) return Fail(error, "xcorr: fft_size must be >= 0 (0: automatic)");
  return true;
}

bool XcorrTofEstimator::IsValidSetup(const Signal& reference, const XcorrOptions& options, int record_samples,
                                     double sample_rate_hz, std::string* error) {
  if (!options.IsValid(error)) return false;
  if (!CheckReference(reference, sample_rate_hz, "xcorr", error)) return false;
  if (record_samples < 2) return Fail(error, "xcorr: record_samples must be >= 2");
  if (static_cast<long>(reference.samples.size()) > record_samples)
    return Fail(error, "xcorr: the reference is longer than the record");
  const long minimum = options.allow_partial_overlap
                           ? static_cast<long>(record_samples) + static_cast<long>(reference.samples.size()) - 1
                           : record_samples;
  if (options.fft_size != 0 && options.fft_size < minimum)
    return Fail(error, "xcorr: fft_size " + std::to_string(options.fft_size) + " is below the " +
                           std::to_string(minimum) + " samples the correlation needs");
  return true;
}

XcorrTofEstimator::XcorrTofEstimator(const Signal& reference, const XcorrOptions& options, int record_samples,
                                     double sample_rate_hz)
    : options_(options) {
  std::string error;
  if (!IsValidSetup(reference, options, record_samples, sample_rate_hz, &error)) throw UpsimError(error);
  reference_meta_.sample_rate_hz = reference.sample_rate_hz;
  reference_meta_.start_s = reference.start_s;
  reference_samples_ = static_cast<int>(reference.samples.size());
  reference_norm_ = std::sqrt(reference.Energy());
  record_samples_ = record_samples;
  sample_rate_hz_ = sample_rate_hz;
  const int n = options.fft_size != 0            ? options.fft_size
                : options.allow_partial_overlap ? NextFastFftSize(record_samples + reference_samples_ - 1)
                                                : NextFastFftSize(record_samples);
  transform_ = std::make_unique<RecordTransform>(n);
  filter_ = std::make_unique<BandMatchedFilter>(reference.samples, n, BandTolerance::EnergyOnly(options.band_loss));
}

XcorrTofEstimator::~XcorrTofEstimator() = default;

TofEstimate XcorrTofEstimator::Estimate(const Signal& record) const {
  return EstimateDetailed(record).estimate;
}

XcorrResult XcorrTofEstimator::EstimateDetailed(const Signal& record) const {
  if (!IsUsableRecord(record, record_samples_, sample_rate_hz_, nullptr)) return XcorrResult{};
  RecordTransform::Work tw;
  transform_->Forward(record.samples.data(), record_samples_, &tw);
  return Detect(tw.spectrum.data(), record.start_s, &record);
}

XcorrResult XcorrTofEstimator::EstimateFromSpectrum(const Complex* record_spectrum, double record_start_s) const {
  if (NeedsSamples()) throw UpsimError("xcorr: EstimateFromSpectrum with min_quality > -1 (quality needs the samples)");
  // What IsUsableRecord checks of samples, on the band: finite, not all zero.
  bool any = false;
  for (int k = filter_->band_lo(); k <= filter_->band_hi(); ++k) {
    const Complex& v = record_spectrum[k];
    if (!std::isfinite(v.real()) || !std::isfinite(v.imag())) return XcorrResult{};
    any = any || v != Complex(0.0, 0.0);
  }
  if (!any) return XcorrResult{};
  return Detect(record_spectrum, record_start_s, nullptr);
}

XcorrResult XcorrTofEstimator::Detect(const Complex* record_spectrum, double record_start_s,
                                      const Signal* record) const {
  XcorrResult result;
  BandMatchedFilter::Work fw;
  filter_->Correlate(record_spectrum, &fw);

  // Lag interval (samples): TOF = record.start + L / fs - reference.start.
  const double offset = (record_start_s - reference_meta_.start_s) * sample_rate_hz_;
  LagInterval valid;
  if (options_.allow_partial_overlap) {
    valid = {-(reference_samples_ - 1.0), record_samples_ - 1.0};
  } else {
    valid = {0.0, static_cast<double>(record_samples_ - reference_samples_)};
  }
  const LagInterval lags = IntersectWindow(valid, options_.window, offset, sample_rate_hz_);
  CorrelationPeak peak =
      FindCorrelationPeak(*filter_, fw, lags, options_.earliest_peak, options_.use_envelope, options_.refine);
  result.envelope_max = peak.envelope_max;
  result.estimate.status = peak.status;
  if (peak.status == TofStatus::kNoPeak || !std::isfinite(peak.lag)) return result;
  result.peak_value = peak.value;
  result.envelope_tof_s = (peak.envelope_lag + offset) / sample_rate_hz_;
  result.estimate.tof_s = (peak.lag + offset) / sample_rate_hz_;
  if (!record) {
    result.estimate.quality = std::numeric_limits<double>::quiet_NaN();
    return result;
  }
  const double seg =
      SegmentNorm(record->samples, static_cast<long>(std::lround(peak.lag)), reference_samples_);
  result.estimate.quality = (seg > 0.0) ? peak.value / (reference_norm_ * seg) : 0.0;
  if (result.estimate.status == TofStatus::kOk && result.estimate.quality < options_.min_quality)
    result.estimate.status = TofStatus::kNoPeak;
  return result;
}

}  // namespace upsim::positioning
