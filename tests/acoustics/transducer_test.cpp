#include "acoustics/transducer.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "engine/core/fft.h"
#include "engine/core/units.h"

using namespace upsim;
using namespace upsim::acoustics;

namespace {

const std::string kDataDir = std::string(UPSIM_SOURCE_DIR) + "/data/transducers";

// J1 by its power series, independent of std::cyl_bessel_j.
double J1Series(double x) {
  double term = x / 2, sum = term;
  for (int m = 1; m < 80; ++m) {
    term *= -(x * x / 4) / (m * (m + 1.0));
    sum += term;
  }
  return sum;
}

TransducerModel Resonant(double fc, double bw, int order, TransducerPhase phase) {
  TransducerModel m;
  m.name = "test";
  m.kind = TransducerKind::kResonant;
  m.center_frequency_hz = fc;
  m.bandwidth_hz = bw;
  m.order = order;
  m.phase = phase;
  return m;
}

}  // namespace

TEST_CASE("Ideal transducer: flat and omnidirectional") {
  const TransducerModel m = IdealTransducer();
  std::string error;
  CHECK(m.IsValid(&error));
  CHECK(m.name == "ideal");
  for (double f : {1.0, 40e3, 1e6}) CHECK(m.Response(f) == Complex(1.0, 0.0));
  CHECK(m.DirectivityGain(1.0, 40e3) == 1.0);
  CHECK(m.HighestFrequencyHz() == 0.0);
}

TEST_CASE("Resonant band: peak 1 at the centre, -3 dB at the band edges") {
  for (auto phase : {TransducerPhase::kZeroPhase, TransducerPhase::kMinimumPhase}) {
    for (int order : {1, 2, 4}) {
      for (double bw : {1500.0, 5000.0}) {
        const TransducerModel m = Resonant(40e3, bw, order, phase);
        INFO("order " << order << " bw " << bw);
        const double f1 = m.LowerEdgeHz(), f2 = m.UpperEdgeHz();
        CHECK(f2 - f1 == Approx(bw).epsilon(1e-12));
        CHECK(f1 * f2 == Approx(40e3 * 40e3).epsilon(1e-12));
        CHECK(std::abs(m.Response(40e3)) == Approx(1.0).epsilon(1e-12));
        CHECK(std::norm(m.Response(f1)) == Approx(0.5).epsilon(1e-9));
        CHECK(std::norm(m.Response(f2)) == Approx(0.5).epsilon(1e-9));
        // The peak is the centre: every other frequency is lower.
        for (double f = 30e3; f <= 50e3; f += 137.0) CHECK(std::abs(m.Response(f)) <= 1.0 + 1e-12);
        CHECK(std::abs(m.Response(f2 + 3 * bw)) < 0.2);
        CHECK(m.Response(-41e3) == std::conj(m.Response(41e3)));
        CHECK(m.HighestFrequencyHz() == f2);
      }
    }
  }
  // Zero phase: real and positive; minimum phase: same magnitude, phase 0 at the centre.
  const TransducerModel z = Resonant(40e3, 5e3, 2, TransducerPhase::kZeroPhase);
  const TransducerModel mp = Resonant(40e3, 5e3, 2, TransducerPhase::kMinimumPhase);
  for (double f = 20e3; f <= 60e3; f += 1e3) {
    CHECK(z.Response(f).imag() == 0.0);
    CHECK(std::abs(mp.Response(f)) == Approx(std::abs(z.Response(f))).epsilon(1e-12));
  }
  CHECK(std::abs(std::arg(mp.Response(40e3))) < 1e-12);
}

TEST_CASE("Minimum-phase band is causal: no impulse-response energy before t = 0") {
  const TransducerModel m = Resonant(40e3, 5e3, 2, TransducerPhase::kMinimumPhase);
  const int n = 1 << 16;
  const double fs = 1e6;
  RealFft fft(n);
  std::vector<Complex> spec(fft.spectrum_size());
  for (int b = 0; b < fft.spectrum_size(); ++b) spec[b] = m.Response(b * fs / n);
  spec.back() = spec.back().real();
  std::vector<double> h(n);
  fft.Inverse(spec.data(), h.data());
  double early = 0, total = 0;
  for (int i = 0; i < n; ++i) {
    total += h[i] * h[i];
    if (i >= n / 2) early += h[i] * h[i];  // negative times of the circular response
  }
  CHECK(early / total < 1e-6);
}

TEST_CASE("Wideband band: -3 dB at low_hz and high_hz, flat in between") {
  TransducerModel m;
  m.name = "mems";
  m.kind = TransducerKind::kWideband;
  m.low_hz = 10e3;
  m.high_hz = 70e3;
  m.order = 2;
  std::string error;
  REQUIRE(m.IsValid(&error));
  CHECK(std::norm(m.Response(10e3)) == Approx(0.5).epsilon(1e-9));
  CHECK(std::norm(m.Response(70e3)) == Approx(0.5).epsilon(1e-9));
  for (double f = 20e3; f <= 45e3; f += 1e3) CHECK(std::abs(AmplitudeToDb(std::abs(m.Response(f)))) < 0.25);
  CHECK(m.HighestFrequencyHz() == 70e3);
}

TEST_CASE("Piston directivity is 2 J1(ka sin th) / (ka sin th)") {
  TransducerModel m = IdealTransducer();
  m.directivity = Directivity::kPiston;
  m.piston_radius_m = 0.0047;
  m.speed_of_sound_m_s = 343.0;
  const double f = 40e3, ka = kTwoPi * f / 343.0 * 0.0047;
  CHECK(m.DirectivityGain(0.0, f) == 1.0);
  for (double deg = 1; deg <= 90; deg += 7) {
    const double u = ka * std::sin(deg * kPi / 180);
    CHECK(m.DirectivityGain(deg * kPi / 180, f) == Approx(2 * J1Series(u) / u).margin(1e-12));
  }
  // -6 dB at u = 2.2152 (+-40 deg for the MA40S4S model), first null at u = 3.8317.
  CHECK(m.DirectivityGain(std::asin(2.2152 / ka), f) == Approx(0.5).margin(1e-4));
  const TransducerModel wide = [&] {
    auto w = m;
    w.piston_radius_m = 0.01;
    return w;
  }();
  const double ka2 = kTwoPi * f / 343.0 * 0.01;
  CHECK(std::abs(wide.DirectivityGain(std::asin(3.8317 / ka2), f)) < 1e-4);
  // Behind the baffle: back_gain times the mirrored front pattern.
  CHECK(m.DirectivityGain(kPi, f) == 0.0);
  m.back_gain = 0.1;
  CHECK(m.DirectivityGain(kPi - 0.3, f) == Approx(0.1 * m.DirectivityGain(0.3, f)));
  // Omni ignores the angle.
  CHECK(IdealTransducer().DirectivityGain(2.0, f) == 1.0);
}

TEST_CASE("Shipped models load, validate and name their sources") {
  const auto names = AvailableTransducers(kDataDir);
  for (const char* want : {"ideal", "ma40s4s", "pvdf60", "prowave_wide", "spm0204"}) {
    CHECK(std::find(names.begin(), names.end(), want) != names.end());
  }
  for (const auto& name : names) {
    TransducerModel m;
    std::string error;
    INFO(name << ": " << error);
    REQUIRE(LoadTransducer(name, kDataDir, &m, &error));
    CHECK(m.name == name);
    CHECK(m.IsValid(&error));
    CHECK(!m.source.empty());
  }
  TransducerModel m;
  std::string error;
  REQUIRE(LoadTransducer("ma40s4s", kDataDir, &m, &error));
  CHECK(m.center_frequency_hz == 40e3);
  CHECK(m.bandwidth_hz == 5e3);
  CHECK(m.source_level_db_spl == 120);
  CHECK(m.sensitivity_db_re_1v_per_pa == -43);
  // The beam: -6 dB at about +-40 deg at 40 kHz (datasheet ~80 deg).
  m.speed_of_sound_m_s = 343.0;
  CHECK(m.DirectivityGain(40.0 * kPi / 180, 40e3) == Approx(0.5).margin(0.01));
  REQUIRE(LoadTransducer("pvdf60", kDataDir, &m, &error));
  CHECK(m.center_frequency_hz / m.bandwidth_hz == Approx(12));
  CHECK(m.source_level_db_spl == 105);
  CHECK(m.sensitivity_db_re_1v_per_pa == -60);
  REQUIRE(LoadTransducer("spm0204", kDataDir, &m, &error));
  CHECK(m.LowerEdgeHz() == 10e3);
  CHECK(m.UpperEdgeHz() == 70e3);
  REQUIRE(LoadTransducer("prowave_wide", kDataDir, &m, &error));
  CHECK(m.UpperEdgeHz() - m.LowerEdgeHz() == Approx(30e3));
}

TEST_CASE("Unknown names and malformed model files are refused") {
  TransducerModel m;
  std::string error;
  CHECK_FALSE(LoadTransducer("nonexistent", kDataDir, &m, &error));
  CHECK(error.find("unknown transducer") != std::string::npos);
  CHECK(error.find("ma40s4s") != std::string::npos);  // lists what is available
  CHECK_FALSE(LoadTransducer("../transducers/ma40s4s", kDataDir, &m, &error));
  CHECK_FALSE(LoadTransducer("", kDataDir, &m, &error));
  const std::string good = "name x\nkind resonant\ncenter_frequency_hz 40000\nbandwidth_hz 5000\n";
  CHECK(ParseTransducer(good, "t", &m, &error));
  CHECK(ParseTransducer("# comment\n" + good + "order 2  # trailing comment\n", "t", &m, &error));
  CHECK(m.order == 2);
  for (const std::string& bad : std::vector<std::string>{
           good + "colour blue\n",        // unknown key
           good + "order two\n",          // not a number
           good + "order 2.5\n",          // not an integer
           good + "bandwidth_hz 6000\n",  // given twice
           good + "kind pizza\n",         // bad enum (and twice)
           std::string("kind resonant\ncenter_frequency_hz 40000\nbandwidth_hz 5000\n"),  // no name
           std::string("name x\n"),                                                       // no kind
           std::string("name x\nkind resonant\ncenter_frequency_hz 40000\n"),  // bandwidth missing (0)
           good + "directivity piston\n",                                      // no radius
           good + "phase sideways\n",
           good + "source_level_db_spl\n",  // missing value
           good + "center_frequency_hz inf\n",
       }) {
    INFO(bad);
    error.clear();
    CHECK_FALSE(ParseTransducer(bad, "t", &m, &error));
    CHECK(!error.empty());
  }
}

TEST_CASE("TransducerModel::IsValid refuses every invalid field") {
  std::string error;
  auto refused = [&](auto mutate) {
    TransducerModel m = Resonant(40e3, 5e3, 2, TransducerPhase::kZeroPhase);
    mutate(m);
    error.clear();
    return !m.IsValid(&error) && !error.empty();
  };
  CHECK_FALSE(refused([](TransducerModel&) {}));
  CHECK(refused([](TransducerModel& m) { m.name = ""; }));
  CHECK(refused([](TransducerModel& m) { m.center_frequency_hz = 0; }));
  CHECK(refused([](TransducerModel& m) { m.center_frequency_hz = NAN; }));
  CHECK(refused([](TransducerModel& m) { m.bandwidth_hz = 0; }));
  CHECK(refused([](TransducerModel& m) { m.bandwidth_hz = 80e3; }));
  CHECK(refused([](TransducerModel& m) { m.order = 0; }));
  CHECK(refused([](TransducerModel& m) { m.order = 9; }));
  CHECK(refused([](TransducerModel& m) { m.kind = static_cast<TransducerKind>(9); }));
  CHECK(refused([](TransducerModel& m) { m.phase = static_cast<TransducerPhase>(9); }));
  CHECK(refused([](TransducerModel& m) { m.kind = TransducerKind::kWideband; }));  // low/high unset
  CHECK(refused([](TransducerModel& m) {
    m.kind = TransducerKind::kWideband;
    m.low_hz = 50e3;
    m.high_hz = 40e3;
  }));
  CHECK(refused([](TransducerModel& m) { m.directivity = Directivity::kPiston; }));
  CHECK(refused([](TransducerModel& m) {
    m.directivity = Directivity::kPiston;
    m.piston_radius_m = 0.005;
    m.back_gain = 2;
  }));
  CHECK(refused([](TransducerModel& m) { m.directivity = static_cast<Directivity>(5); }));
  CHECK(refused([](TransducerModel& m) { m.speed_of_sound_m_s = 0; }));
  CHECK(refused([](TransducerModel& m) { m.source_level_db_spl = INFINITY; }));
  CHECK(refused([](TransducerModel& m) { m.source_level_db_spl = 300; }));
  CHECK(refused([](TransducerModel& m) { m.sensitivity_db_re_1v_per_pa = 100; }));
  CHECK(refused([](TransducerModel& m) { m.sensitivity_db_re_1v_per_pa = -INFINITY; }));
}
