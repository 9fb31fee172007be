// Time-of-flight (TOF) estimators: the common interface.
//
// A TOF estimator turns one received record into one time of flight. Every estimator of upsim
// (threshold, xcorr, phase_mvs, fmcw, template_xcorr; see the tof_*.h headers) derives from
// TofEstimator, is built once for a given reference and record length (FFT plans, reference
// spectra, filters are made in the constructor) and then answers Estimate() cheaply, from any
// number of threads at once (Estimate() is const and uses per-call scratch only).
//
// Time conventions (the whole of positioning/ uses them):
//   * The record's sample n stands at t = record.start_s + n / record.sample_rate_hz on the
//     scene's time axis (t = 0 the emission instant, see engine/core/units.h).
//   * The reference is the transmitter's emission as a Signal whose start_s is the emission
//     start on the same axis (the engine may pass the transducer-filtered emission instead:
//     it is just a Signal; the estimator then measures the delay of that signal).
//   * TOF = (arrival time of the reference's sample 0 in the record) - reference.start_s.
//     A record that is the reference delayed by D seconds (record(t) = reference(t - D)) has
//     TOF = D, whatever record.start_s is.
//   * Pulse-echo ranging (transmitter and receiver side by side, a reflector): the distance is
//     c TOF / 2; the direct crosstalk is skipped with the search window (TofSearchWindow).
//
// Bad data never throws: a record of another length than the one the estimator was built for,
// another sample rate, NaN or infinite samples, an all-zero record, or a record shorter than the
// reference give status kInvalidInput. Bad configurations are refused before construction by
// the estimator's static IsValidSetup() (or by MakeTofEstimator, tof_factory.h); constructing
// from a configuration that IsValidSetup() refuses throws UpsimError (a broken contract).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "engine/core/signal.h"

namespace upsim::positioning {

enum class TofStatus : int {
  kOk = 0,
  kNoPeak = 1,        // nothing rose above the detection level / quality floor
  kAmbiguous = 2,     // a result exists but the estimator could not tell it from another one
  kOutOfRange = 3,    // the arrival lies outside what the estimator can measure (window, T/2)
  kInvalidInput = 4,  // the record cannot be processed (length, rate, NaN, all zero, ...)
};

// "ok", "no_peak", "ambiguous", "out_of_range", "invalid_input".
const char* TofStatusName(TofStatus status);

struct TofEstimate {
  // Seconds; NaN unless status is kOk, or kAmbiguous / kOutOfRange where the estimator's header
  // says what value it reports then.
  double tof_s = std::numeric_limits<double>::quiet_NaN();
  // A figure of merit, larger is better; each estimator's header says what it is.
  double quality = 0.0;
  TofStatus status = TofStatus::kInvalidInput;
};

// How a correlation maximum found on the sample grid is refined to a fraction of a sample.
enum class TofRefine : int {
  kNone = 0,         // the best sample of the full-rate grid
  kParabolic = 1,    // three-point parabola through the best sample and its two neighbours
  kBandLimited = 2,  // the maximum of the band-limited (continuous) correlation by Newton steps
                     // on its exact derivatives: the maximum-likelihood delay for white noise
};
// "none", "parabolic", "band_limited".
const char* TofRefineName(TofRefine refine);
// Parses the names above; false (and *refine untouched) for anything else.
bool ParseTofRefine(const std::string& name, TofRefine* refine);
bool IsKnownTofRefine(TofRefine refine);

// The TOF interval an estimator searches, in seconds (same TOF convention as above).
// min_tof_s is also the blanking interval of pulse-echo ranging: set it past the direct
// crosstalk. Each estimator clips the window further to what its record can hold.
struct TofSearchWindow {
  double min_tof_s = 0.0;                                      // default: no acausal arrivals
  double max_tof_s = std::numeric_limits<double>::infinity();  // default: as far as the record
  bool IsValid(std::string* error) const;
};

class TofEstimator {
 public:
  virtual ~TofEstimator();
  // Thread-safe: may be called from several threads at once on one object.
  virtual TofEstimate Estimate(const Signal& record) const = 0;
  // The scene's type name: "threshold", "xcorr", "phase_mvs", "fmcw", "template_xcorr".
  virtual const char* type() const = 0;
};

// Checks a record against the length and rate an estimator was built for: finite samples, not
// all zero, the expected length and sample rate. Returns false and says why in *why (optional).
bool IsUsableRecord(const Signal& record, int record_samples, double sample_rate_hz, std::string* why);

}  // namespace upsim::positioning
