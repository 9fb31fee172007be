// TOF estimator throughput: estimates per second on one core, and the ratio to the time FFTW
// alone needs for the transforms each estimator makes per estimate (timed separately with the
// same plan sizes). Prints figures; asserts nothing.
//
// Workloads (issue 4): a 25 ms record at 1 MHz with a 15 ms reference (35-45 kHz linear chirp,
// 1 ms raised-cosine edges, i.e. a few kHz around 40 kHz as after a transducer), white noise at
// record SNR 0 dB; phase_mvs on Saad's FHSS (16 hops x 2.2 ms, 28-35 kHz) at 117.5 kHz with 401
// candidates; fmcw on three 5 ms periods of the chirp; template_xcorr on 5 ms pulse and echo.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <memory>
#include <vector>

#include "engine/core/fft.h"
#include "engine/core/rng.h"
#include "engine/core/units.h"
#include "positioning/tof_factory.h"

using namespace upsim;
using namespace upsim::positioning;

namespace {

// Thread CPU time per call: on a shared machine (the build host runs several jobs on 2 cores)
// wall time measures the neighbours; CPU time of this thread measures us.
double ThreadSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double SecondsPerCall(const std::function<void(int)>& f, double budget_s = 0.5) {
  for (int i = 0; i < 3; ++i) f(i);  // warm-up
  int calls = 0;
  const double t0 = ThreadSeconds();
  double elapsed = 0.0;
  do {
    for (int i = 0; i < 16; ++i) f(calls + i);
    calls += 16;
    elapsed = ThreadSeconds() - t0;
  } while (elapsed < budget_s);
  return elapsed / calls;
}

std::vector<double> Chirp(double f1, double f2, double dur, double fs, double edge) {
  const int n = static_cast<int>(std::lround(dur * fs)), ne = static_cast<int>(std::lround(edge * fs));
  std::vector<double> s(n);
  for (int i = 0; i < n; ++i) {
    const double t = i / fs;
    double w = 1.0;
    if (i < ne) w = 0.5 - 0.5 * std::cos(kPi * i / ne);
    if (i >= n - ne) w = 0.5 - 0.5 * std::cos(kPi * (n - 1 - i) / ne);
    s[i] = w * std::sin(kTwoPi * (f1 * t + 0.5 * (f2 - f1) / dur * t * t));
  }
  return s;
}

// Integer-sample placement plus noise (the bench measures speed, not accuracy).
std::vector<Signal> Records(const std::vector<double>& s, double fs, int n, double start, double delay_s,
                            double snr_db, int count) {
  std::vector<Signal> out;
  double es = 0.0;
  for (double v : s) es += v * v;
  const double sigma = std::sqrt(es / (n * DbToPower(snr_db)));
  for (int c = 0; c < count; ++c) {
    Signal r{fs, start, std::vector<double>(n, 0.0)};
    const long d = std::lround((delay_s - start) * fs) + c;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (d + static_cast<long>(i) < n && d + static_cast<long>(i) >= 0) r.samples[d + i] += s[i];
    RngKey key;
    key.seed = 1;
    key.trial = c;
    key.purpose = RngPurpose::kNoise;
    RngStream rng(key);
    for (double& v : r.samples) v += sigma * rng.Normal();
    out.push_back(std::move(r));
  }
  return out;
}

double FftSeconds(const std::vector<int>& real_sizes, const std::vector<int>& complex_sizes) {
  std::vector<std::unique_ptr<RealFft>> r;
  std::vector<std::unique_ptr<ComplexFft>> c;
  for (int n : real_sizes) r.push_back(std::make_unique<RealFft>(n));
  for (int n : complex_sizes) c.push_back(std::make_unique<ComplexFft>(n));
  FftwVector<double> x(*std::max_element(real_sizes.begin(), real_sizes.end(), std::less<>()) + 2, 0.1);
  int cmax = 1;
  for (int n : complex_sizes) cmax = std::max(cmax, n);
  for (int n : real_sizes) cmax = std::max(cmax, n / 2 + 1);
  FftwVector<Complex> a(cmax, Complex(0.1, 0.2)), b(cmax);
  return SecondsPerCall([&](int) {
    for (auto& f : r) f->Forward(x.data(), b.data());
    for (auto& f : c) f->Inverse(a.data(), b.data());
  });
}

void Report(const char* what, double sec, double fft_sec, const char* transforms) {
  if (fft_sec <= 0.0) {
    std::printf("%-44s %9.0f /s  %8.1f us  (no transform)\n", what, 1.0 / sec, sec * 1e6);
    return;
  }
  std::printf("%-44s %9.0f /s  %8.1f us  FFTW alone %7.1f us (%s)  ratio %5.2f\n", what, 1.0 / sec, sec * 1e6,
              fft_sec * 1e6, transforms, sec / fft_sec);
}

}  // namespace

int main() {
  std::printf("TOF estimator throughput, one thread, thread CPU time (FFTW_ESTIMATE plans)\n");
  const double fs = 1e6;
  const int n = 25000;
  const Signal ref{fs, 0.0, Chirp(35e3, 45e3, 15e-3, fs, 1e-3)};
  const std::vector<Signal> recs = Records(ref.samples, fs, n, 0.0, 4.321e-3, 0.0, 8);
  std::string err;

  auto run = [&](const TofEstimatorSpec& spec, const Signal& reference, const std::vector<Signal>& records,
                 int rec_n, double rate, const char* label) -> std::pair<double, const TofEstimator*> {
    static std::vector<std::unique_ptr<TofEstimator>> keep;
    keep.push_back(MakeTofEstimator(spec, reference, rec_n, rate, &err));
    if (!keep.back()) {
      std::printf("%s: %s\n", label, err.c_str());
      return {0.0, nullptr};
    }
    const TofEstimator* e = keep.back().get();
    volatile double sink = 0.0;
    const double sec =
        SecondsPerCall([&](int i) { sink = sink + e->Estimate(records[i % records.size()]).tof_s; });
    return {sec, e};
  };

  TofEstimatorSpec spec;
  spec.type = "xcorr";
  spec.xcorr.refine = TofRefine::kParabolic;
  spec.xcorr.earliest_peak = 0.7;
  {
    auto [sec, e] = run(spec, ref, recs, n, fs, "xcorr");
    const auto* x = dynamic_cast<const XcorrTofEstimator*>(e);
    const int nf = x->filter().fft_size(), m = x->filter().decimated_size();
    const double f = FftSeconds({nf}, {m});
    char t[64];
    std::snprintf(t, sizeof t, "r2c %d + c2c %d", nf, m);
    Report("xcorr parabolic earliest_peak 0.7 (target 4000/s)", sec, f, t);
    spec.xcorr.refine = TofRefine::kBandLimited;
    Report("xcorr band_limited earliest_peak 0.7", run(spec, ref, recs, n, fs, "xcorr").first, f, t);
    spec.xcorr.refine = TofRefine::kParabolic;
    spec.xcorr.use_envelope = true;
    Report("xcorr envelope parabolic", run(spec, ref, recs, n, fs, "xcorr").first, f, t);
    spec.xcorr.use_envelope = false;
    // The same correlation done naively at 1 MHz: r2c + full c2r (the correlation) + full complex
    // inverse (the analytic envelope).
    const int nl = NextFastFftSize(n);
    const double naive = FftSeconds({nl}, {nl, nl / 2 + 1});
    std::printf(
        "%-44s %9s     FFTW alone %7.1f us (r2c %d + c2r + c2c %d): the transforms a full-rate envelope "
        "needs\n",
        "  (for comparison)", "", naive * 1e6, nl, nl);
  }
  {
    spec.type = "threshold";
    spec.threshold.noise_window_s = 2e-3;
    Report("threshold rectified noise x5", run(spec, ref, recs, n, fs, "threshold").first, 0.0, "none");
    spec.threshold.detector = ThresholdDetector::kEnvelope;
    auto [sec, e] = run(spec, ref, recs, n, fs, "threshold");
    const BandMatchedFilter* b = dynamic_cast<const ThresholdTofEstimator*>(e)->band();
    char t[64];
    std::snprintf(t, sizeof t, "r2c %d + c2c %d", b->fft_size(), b->decimated_size());
    Report("threshold envelope noise x5", sec, FftSeconds({b->fft_size()}, {b->decimated_size()}), t);
  }
  {
    // fmcw: three 5 ms periods of the chirp (15 ms) in the 25 ms record.
    const std::vector<double> one = Chirp(35e3, 45e3, 5e-3, fs, 0.0);
    Signal periodic{fs, 0.0, std::vector<double>(3 * one.size())};
    for (std::size_t i = 0; i < periodic.samples.size(); ++i) periodic.samples[i] = one[i % one.size()];
    const std::vector<Signal> frecs = Records(periodic.samples, fs, n, 0.0, 0.4e-3, 0.0, 8);
    TofEstimatorSpec f;
    f.type = "fmcw";
    f.fmcw.f_start_hz = 35e3;
    f.fmcw.f_stop_hz = 45e3;
    f.fmcw.period_s = 5e-3;
    f.fmcw.n_periods = 3;
    f.fmcw.zero_pad_factor = 4;
    const double ff = FftSeconds({2}, {2 * 5000 * 4});
    Report("fmcw 3 x 5 ms, zero-pad 4", run(f, periodic, frecs, n, fs, "fmcw").first, ff, "c2c 40000");
    f.fmcw.reference_shift_s = 0.2e-3;
    Report("fmcw modified t0 = 0.2 ms", run(f, periodic, frecs, n, fs, "fmcw").first, ff, "c2c 40000");
  }
  {
    // template_xcorr: 5 ms emission at t = 1 ms (feedthrough), echo 8 ms later, in the 25 ms record.
    const Signal e5{fs, 1e-3, Chirp(35e3, 45e3, 5e-3, fs, 0.5e-3)};
    std::vector<Signal> trecs = Records(e5.samples, fs, n, 0.0, 1e-3, 20.0, 8);
    const std::vector<Signal> echoes = Records(e5.samples, fs, n, 0.0, 9e-3, 20.0, 8);
    for (int c = 0; c < 8; ++c)
      for (int i = 0; i < n; ++i) trecs[c].samples[i] += 0.3 * echoes[c].samples[i];
    TofEstimatorSpec t;
    t.type = "template_xcorr";
    t.template_xcorr.template_record = trecs[0];
    t.template_xcorr.template_tof_s = 8e-3;
    auto [sec, est] = run(t, e5, trecs, n, fs, "template_xcorr");
    const auto* te = dynamic_cast<const TemplateXcorrTofEstimator*>(est);
    const int nf = te->pulse_filter().fft_size(), m1 = te->pulse_filter().decimated_size(),
              m2 = te->echo_filter().decimated_size();
    char tt[80];
    std::snprintf(tt, sizeof tt, "r2c %d + c2c %d + c2c %d", nf, m1, m2);
    Report("template_xcorr 5 ms pulse + echo", sec, FftSeconds({nf}, {m1, m2}), tt);
  }
  {
    // phase_mvs on Saad's FHSS at 117.5 kHz: 16 hops of 2.2 ms, 401 candidates, 50 ms record.
    const double fss = 117.5e3;
    const int order[16] = {3, 11, 6, 0, 14, 9, 1, 12, 5, 15, 8, 2, 10, 7, 13, 4};
    const int ns = static_cast<int>(std::ceil(35.2e-3 * fss));
    Signal fh{fss, 0.0, std::vector<double>(ns, 0.0)};
    TofEstimatorSpec p;
    p.type = "phase_mvs";
    for (int h = 0; h < 16; ++h) {
      const double f = 28e3 + 460.0 * order[h], t0 = h * 2.2e-3;
      p.phase_mvs.hops.push_back({t0, 2.2e-3, f});
      for (int i = 0; i < ns; ++i) {
        const double t = i / fss - t0;
        if (t < 0 || t >= 2.2e-3) continue;
        const double e = 0.1e-3;  // raised-cosine hop edges (a transducer smooths the hops)
        const double w = t < e ? 0.5 - 0.5 * std::cos(kPi * t / e)
                               : (2.2e-3 - t < e ? 0.5 - 0.5 * std::cos(kPi * (2.2e-3 - t) / e) : 1.0);
        fh.samples[i] += w * std::sin(kTwoPi * f * t);
      }
    }
    p.phase_mvs.window_samples = 400;
    const int nrec = static_cast<int>(std::lround(50e-3 * fss));
    const std::vector<Signal> precs = Records(fh.samples, fss, nrec, 0.0, 5.1e-3, 0.0, 8);
    auto [sec, est] = run(p, fh, precs, nrec, fss, "phase_mvs");
    (void)est;
    XcorrTofEstimator coarse(fh, p.phase_mvs.xcorr, nrec, fss);
    const int nf = coarse.filter().fft_size(), m = coarse.filter().decimated_size();
    char t[64];
    std::snprintf(t, sizeof t, "r2c %d + c2c %d", nf, m);
    Report("phase_mvs FHSS 117.5 kHz 401 x 16 (target 2000/s)", sec, FftSeconds({nf}, {m}), t);
  }
  return 0;
}
