#include "positioning/tof_band_correlator.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace upsim::positioning {

RecordTransform::RecordTransform(int fft_size) : fft_(fft_size) {}

void RecordTransform::Forward(const double* samples, int n, Work* work) const {
  const int size = fft_.size();
  work->padded.Resize(size);
  work->spectrum.Resize(fft_.spectrum_size());
  const int m = std::min(n, size);
  std::memcpy(work->padded.data(), samples, sizeof(double) * m);
  if (size > m) std::memset(work->padded.data() + m, 0, sizeof(double) * (size - m));
  fft_.Forward(work->padded.data(), work->spectrum.data());
}

BandTolerance BandTolerance::EnergyOnly(double share) {
  return {share, std::numeric_limits<double>::infinity()};
}

BandMatchedFilter::BandMatchedFilter(const std::vector<double>& reference, int fft_size, BandTolerance band,
                                     bool unit_weights, int oversampling,
                                     const std::vector<double>* band_reference)
    : n_(fft_size) {
  if (static_cast<int>(reference.size()) > fft_size || reference.empty())
    throw UpsimError("BandMatchedFilter: reference empty or longer than the FFT");
  if (band_reference && (static_cast<int>(band_reference->size()) > fft_size || band_reference->empty()))
    throw UpsimError("BandMatchedFilter: band reference empty or longer than the FFT");
  RealFft fft(fft_size);
  const std::vector<Complex> s = fft.Forward(reference);
  const std::vector<Complex> sb = band_reference ? fft.Forward(*band_reference) : std::vector<Complex>();
  const std::vector<Complex>& band_spectrum = band_reference ? sb : s;
  const int nb = static_cast<int>(s.size());
  for (double v : reference) energy_ += v * v;
  // Weighted energies per bin: |S|^2 and f^2 |S|^2 (one-sided weights cancel in ratios).
  std::vector<double> p(nb), pf(nb);
  double tp = 0.0, tpf = 0.0;
  for (int k = 0; k < nb; ++k) {
    p[k] = std::norm(band_spectrum[k]);
    pf[k] = p[k] * static_cast<double>(k) * k;
    tp += p[k];
    tpf += pf[k];
  }
  if (!(tp > 0.0)) throw UpsimError("BandMatchedFilter: reference has no energy");
  // Trim each end while the dropped fractions stay within band_loss / 2 per side.
  const double lim_p = 0.5 * band.energy * tp, lim_pf = 0.5 * band.carrier * tpf;
  int lo = 0, hi = nb - 1;
  double dp = 0.0, dpf = 0.0;
  while (lo < hi && dp + p[lo] <= lim_p && dpf + pf[lo] <= lim_pf) {
    dp += p[lo];
    dpf += pf[lo];
    ++lo;
  }
  dp = dpf = 0.0;
  while (hi > lo && dp + p[hi] <= lim_p && dpf + pf[hi] <= lim_pf) {
    dp += p[hi];
    dpf += pf[hi];
    --hi;
  }
  k_lo_ = lo;
  k_hi_ = hi;
  double sum = 0.0, sumf = 0.0, sumff = 0.0;
  for (int k = lo; k <= hi; ++k) {
    sum += p[k];
    sumf += p[k] * k;
    sumff += pf[k];
  }
  dropped_energy_ = std::max(0.0, 1.0 - sum / tp);
  dropped_carrier_ = tpf > 0.0 ? std::max(0.0, 1.0 - sumff / tpf) : 0.0;
  mean_frequency_ = sumf / sum / n_;
  k_c_ = static_cast<int>(std::lround(sumf / sum));
  k_c_ = std::clamp(k_c_, lo, hi);
  weights_.resize(hi - lo + 1);
  for (int k = lo; k <= hi; ++k) {
    const double w = (k == 0 || 2 * k == n_) ? 1.0 : 2.0;
    weights_[k - lo] = (unit_weights ? Complex(1.0, 0.0) : std::conj(s[k])) * (w / n_);
  }
  const int want = std::max(16, oversampling * band_bins());
  m_ = std::min(n_, NextFastFftSize(want));
  small_ = std::make_unique<ComplexFft>(m_);
}

void BandMatchedFilter::Product(const Complex* record_spectrum, Work* work) const {
  const int nb = band_bins();
  work->product.Resize(nb);
  Complex* z = work->product.data();
  const Complex* x = record_spectrum + k_lo_;
  const Complex* w = weights_.data();
  for (int i = 0; i < nb; ++i) z[i] = Mul(x[i], w[i]);
}

void BandMatchedFilter::Correlate(const Complex* record_spectrum, Work* work) const {
  Product(record_spectrum, work);
  work->scratch.Resize(m_);
  work->baseband.Resize(m_);
  Complex* in = work->scratch.data();
  std::memset(static_cast<void*>(in), 0, sizeof(Complex) * m_);
  const int nb = band_bins();
  const Complex* z = work->product.data();
  int idx = (k_lo_ - k_c_) % m_;
  if (idx < 0) idx += m_;
  for (int i = 0; i < nb; ++i) {
    in[idx] += z[i];
    if (++idx == m_) idx = 0;
  }
  small_->Inverse(in, work->baseband.data());
}

Complex BandMatchedFilter::DecimatedAnalytic(const Work& work, int m) const {
  // c_a(m N / M) = exp(j 2 pi k_c m / M) baseband[m].
  const double ph = kTwoPi * static_cast<double>((static_cast<long long>(k_c_) * m) % m_) / m_;
  return work.baseband[m] * std::polar(1.0, ph);
}

namespace {
// Phasors exp(j 2 pi k t / N) for k = k_lo.., re-seeded every 256 bins against drift.
constexpr int kReseed = 256;
}  // namespace

Complex BandMatchedFilter::Analytic(const Work& work, double lag) const {
  // Four interleaved phasor chains (independent multiply chains run in parallel), re-seeded
  // from std::polar every kReseed bins against rounding drift.
  const int nb = band_bins();
  const double w = kTwoPi * lag / n_;
  const Complex step = std::polar(1.0, w);
  const Complex step4 = Mul(Mul(step, step), Mul(step, step));
  const Complex* z = work.product.data();
  double re[4] = {0, 0, 0, 0}, im[4] = {0, 0, 0, 0};
  for (int i0 = 0; i0 < nb; i0 += kReseed) {
    Complex p[4];
    p[0] = std::polar(1.0, std::fmod(w * (k_lo_ + i0), kTwoPi));
    for (int j = 1; j < 4; ++j) p[j] = Mul(p[j - 1], step);
    const int i1 = std::min(nb, i0 + kReseed);
    int i = i0;
    for (; i + 4 <= i1; i += 4) {
      for (int j = 0; j < 4; ++j) {
        const Complex v = Mul(z[i + j], p[j]);
        re[j] += v.real();
        im[j] += v.imag();
        p[j] = Mul(p[j], step4);
      }
    }
    for (int j = 0; i < i1; ++i, ++j) {
      const Complex v = Mul(z[i], p[j]);
      re[0] += v.real();
      im[0] += v.imag();
    }
  }
  return Complex(re[0] + re[1] + re[2] + re[3], im[0] + im[1] + im[2] + im[3]);
}

void BandMatchedFilter::AnalyticWithDerivatives(const Work& work, double lag, Complex* c, Complex* d1,
                                                Complex* d2) const {
  const int nb = band_bins();
  const double w = kTwoPi * lag / n_;
  const double dw = kTwoPi / n_;
  const Complex step = std::polar(1.0, w);
  const Complex step2 = Mul(step, step);
  Complex a0[2] = {0.0, 0.0}, a1[2] = {0.0, 0.0}, a2[2] = {0.0, 0.0};
  const Complex* z = work.product.data();
  for (int i0 = 0; i0 < nb; i0 += kReseed) {
    Complex p[2];
    p[0] = std::polar(1.0, std::fmod(w * (k_lo_ + i0), kTwoPi));
    p[1] = Mul(p[0], step);
    const int i1 = std::min(nb, i0 + kReseed);
    int i = i0;
    for (; i + 2 <= i1; i += 2) {
      for (int j = 0; j < 2; ++j) {
        const double om = dw * (k_lo_ + i + j);
        const Complex v = Mul(z[i + j], p[j]);
        a0[j] += v;
        a1[j] += v * om;
        a2[j] += v * (om * om);
        p[j] = Mul(p[j], step2);
      }
    }
    if (i < i1) {
      const double om = dw * (k_lo_ + i);
      const Complex v = Mul(z[i], p[0]);
      a0[0] += v;
      a1[0] += v * om;
      a2[0] += v * (om * om);
    }
  }
  *c = a0[0] + a0[1];
  *d1 = Complex(0.0, 1.0) * (a1[0] + a1[1]);
  *d2 = -(a2[0] + a2[1]);
}

}  // namespace upsim::positioning
