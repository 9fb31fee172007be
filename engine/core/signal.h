// A sampled real signal with its place on the scene's time axis.
//
// Sample n of a Signal stands at t = start_s + n / sample_rate_hz, where t = 0
// is the emission instant of the scene (see units.h). Emissions, rendered
// records and references all use this one type.
#pragma once

#include <vector>

namespace upsim {

struct Signal {
  double sample_rate_hz = 0.0;
  double start_s = 0.0;  // time of sample 0
  std::vector<double> samples;

  double duration_s() const { return samples.size() / sample_rate_hz; }
  double end_s() const { return start_s + duration_s(); }
  // Sum of squared samples (the discrete energy used for SNRs and the CRLB).
  double Energy() const {
    double e = 0.0;
    for (double x : samples) e += x * x;
    return e;
  }
};

}  // namespace upsim
