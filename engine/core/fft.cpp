#include "engine/core/fft.h"

#include "engine/core/errors.h"

namespace upsim {

std::mutex& FftPlannerMutex() {
  static std::mutex m;
  return m;
}

int NextFastFftSize(int n) {
  if (n <= 1) return 1;
  for (int m = n;; ++m) {
    int r = m;
    for (int p : {2, 3, 5, 7})
      while (r % p == 0) r /= p;
    if (r == 1) return m;
  }
}

namespace {
fftw_complex* C(Complex* p) { return reinterpret_cast<fftw_complex*>(p); }
fftw_complex* C(const Complex* p) { return reinterpret_cast<fftw_complex*>(const_cast<Complex*>(p)); }
bool Aligned(const void* p) { return fftw_alignment_of(static_cast<double*>(const_cast<void*>(p))) == 0; }
}  // namespace

RealFft::RealFft(int n) : n_(n) {
  if (n < 1) throw UpsimError("RealFft: size must be >= 1");
  std::lock_guard<std::mutex> lock(FftPlannerMutex());
  double* r = fftw_alloc_real(n);
  fftw_complex* c = fftw_alloc_complex(n / 2 + 1);
  // Forward keeps its input (the API takes const double*); c2r may destroy its input.
  const unsigned fwd = FFTW_ESTIMATE | FFTW_PRESERVE_INPUT;
  const unsigned inv = FFTW_ESTIMATE | FFTW_DESTROY_INPUT;
  forward_aligned_ = fftw_plan_dft_r2c_1d(n, r, c, fwd);
  forward_any_ = fftw_plan_dft_r2c_1d(n, r, c, fwd | FFTW_UNALIGNED);
  inverse_aligned_ = fftw_plan_dft_c2r_1d(n, c, r, inv);
  inverse_any_ = fftw_plan_dft_c2r_1d(n, c, r, inv | FFTW_UNALIGNED);
  fftw_free(r);
  fftw_free(c);
}

RealFft::~RealFft() {
  std::lock_guard<std::mutex> lock(FftPlannerMutex());
  for (fftw_plan p : {forward_aligned_, forward_any_, inverse_aligned_, inverse_any_})
    if (p) fftw_destroy_plan(p);
}

void RealFft::Forward(const double* in, Complex* out) const {
  const bool aligned = Aligned(in) && Aligned(out);
  fftw_execute_dft_r2c(aligned ? forward_aligned_ : forward_any_, const_cast<double*>(in), C(out));
}

void RealFft::Inverse(Complex* in, double* out) const {
  const bool aligned = Aligned(in) && Aligned(out);
  fftw_execute_dft_c2r(aligned ? inverse_aligned_ : inverse_any_, C(in), out);
}

std::vector<Complex> RealFft::Forward(const std::vector<double>& x) const {
  if (static_cast<int>(x.size()) > n_) throw UpsimError("RealFft::Forward: input longer than the plan");
  std::vector<double> padded(x);
  padded.resize(n_, 0.0);
  std::vector<Complex> out(spectrum_size());
  Forward(padded.data(), out.data());
  return out;
}

std::vector<double> RealFft::InverseScaled(std::vector<Complex> spectrum) const {
  if (static_cast<int>(spectrum.size()) != spectrum_size())
    throw UpsimError("RealFft::InverseScaled: spectrum size does not match the plan");
  std::vector<double> out(n_);
  Inverse(spectrum.data(), out.data());
  const double s = 1.0 / n_;
  for (double& v : out) v *= s;
  return out;
}

ComplexFft::ComplexFft(int n) : n_(n) {
  if (n < 1) throw UpsimError("ComplexFft: size must be >= 1");
  std::lock_guard<std::mutex> lock(FftPlannerMutex());
  fftw_complex* a = fftw_alloc_complex(n);
  fftw_complex* b = fftw_alloc_complex(n);
  const unsigned f = FFTW_ESTIMATE | FFTW_PRESERVE_INPUT;
  forward_aligned_ = fftw_plan_dft_1d(n, a, b, FFTW_FORWARD, f);
  forward_any_ = fftw_plan_dft_1d(n, a, b, FFTW_FORWARD, f | FFTW_UNALIGNED);
  inverse_aligned_ = fftw_plan_dft_1d(n, a, b, FFTW_BACKWARD, f);
  inverse_any_ = fftw_plan_dft_1d(n, a, b, FFTW_BACKWARD, f | FFTW_UNALIGNED);
  fftw_free(a);
  fftw_free(b);
}

ComplexFft::~ComplexFft() {
  std::lock_guard<std::mutex> lock(FftPlannerMutex());
  for (fftw_plan p : {forward_aligned_, forward_any_, inverse_aligned_, inverse_any_})
    if (p) fftw_destroy_plan(p);
}

void ComplexFft::Forward(const Complex* in, Complex* out) const {
  const bool aligned = Aligned(in) && Aligned(out);
  fftw_execute_dft(aligned ? forward_aligned_ : forward_any_, C(in), C(out));
}

void ComplexFft::Inverse(const Complex* in, Complex* out) const {
  const bool aligned = Aligned(in) && Aligned(out);
  fftw_execute_dft(aligned ? inverse_aligned_ : inverse_any_, C(in), C(out));
}

}  // namespace upsim
