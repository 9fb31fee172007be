#include "acoustics/medium.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "engine/core/errors.h"

using namespace upsim;
using namespace upsim::acoustics;

namespace {

// Cramer (1993) written out independently here (direct transcription of physics.md, term by
// term in a different arrangement) to check the library at temperatures without a published value.
double CramerReference(double t, double rh_pct, double p_kpa, double xc) {
  const double T = t + 273.15, p = p_kpa * 1e3;
  const double enh = 1.00062 + 3.14e-8 * p + 5.6e-7 * t * t;
  const double psv = std::exp(1.2811805e-5 * T * T - 1.9509874e-2 * T + 34.04926034 - 6.3536311e3 / T);
  const double xw = rh_pct / 100.0 * enh * psv / p;
  double c = 331.5024 + 0.603055 * t - 0.000528 * t * t;
  c += (51.471935 + 0.1495874 * t - 0.000782 * t * t) * xw;
  c += (-1.82e-7 + 3.73e-8 * t - 2.93e-10 * t * t) * p;
  c += (-85.20931 - 0.228525 * t + 5.91e-5 * t * t) * xc;
  c += -2.835149 * xw * xw - 2.15e-13 * p * p + 29.179762 * xc * xc + 0.000486 * xw * p * xc;
  return c;
}

// ISO 9613-1 transcribed independently (terms split into classical, O2 and N2 parts).
struct IsoTerms {
  double classical, oxygen, nitrogen, fr_n;
};
IsoTerms IsoReference(double f, double t_c, double rh, double p_kpa) {
  const double T = t_c + 273.15, pr = p_kpa / 101.325, tr = T / 293.15;
  const double psat_ratio = std::pow(10.0, -6.8346 * std::pow(273.16 / T, 1.261) + 4.6151);
  const double h = rh * psat_ratio / pr;
  const double fr_o = pr * (24 + 4.04e4 * h * (0.02 + h) / (0.391 + h));
  const double fr_n =
      pr * std::pow(tr, -0.5) * (9 + 280 * h * std::exp(-4.170 * (std::pow(tr, -1.0 / 3) - 1)));
  IsoTerms r;
  r.classical = 8.686 * f * f * 1.84e-11 / pr * std::sqrt(tr);
  r.oxygen = 8.686 * f * f * std::pow(tr, -2.5) * 0.01275 * std::exp(-2239.1 / T) / (fr_o + f * f / fr_o);
  r.nitrogen = 8.686 * f * f * std::pow(tr, -2.5) * 0.1068 * std::exp(-3352.0 / T) / (fr_n + f * f / fr_n);
  r.fr_n = fr_n;
  return r;
}

}  // namespace

TEST_CASE("Cramer speed of sound: published values at 20 C") {
  CHECK(SpeedOfSoundCramer(20.0, 0.0, 101.325) == Approx(343.37).margin(0.01));
  CHECK(SpeedOfSoundCramer(20.0, 50.0, 101.325) == Approx(343.99).margin(0.01));
}

TEST_CASE("Cramer speed of sound at 0, 20, 30 C against an independent transcription") {
  for (double t : {0.0, 20.0, 30.0}) {
    for (double rh : {0.0, 50.0, 100.0}) {
      INFO("t = " << t << " rh = " << rh);
      CHECK(SpeedOfSoundCramer(t, rh, 101.325) ==
            Approx(CramerReference(t, rh, 101.325, 0.000314)).epsilon(1e-12));
    }
  }
  // Cramer's zero-frequency speed in dry air (314 ppm CO2) at 0 C: 331.46 m/s.
  CHECK(SpeedOfSoundCramer(0.0, 0.0, 101.325) == Approx(331.46).margin(0.02));
  // About 0.6 m/s per kelvin.
  const double slope =
      (SpeedOfSoundCramer(21.0, 50.0, 101.325) - SpeedOfSoundCramer(19.0, 50.0, 101.325)) / 2;
  CHECK(slope == Approx(0.6).margin(0.03));
}

TEST_CASE("ISO 9613-1 absorption matches the published values at 20 C, 50 %, 101.325 kPa") {
  struct Row {
    double f, alpha;
  };
  // physics.md values (computed from the ISO formula), dB/m.
  for (Row r : {Row{20e3, 0.524}, Row{30e3, 0.937}, Row{40e3, 1.318}, Row{50e3, 1.661}, Row{60e3, 1.980},
                Row{80e3, 2.606}, Row{100e3, 3.280}}) {
    INFO("f = " << r.f);
    CHECK(AirAbsorptionIso9613DbPerM(r.f, 20.0, 50.0, 101.325) == Approx(r.alpha).margin(0.0015));
  }
  CHECK(AirAbsorptionIso9613DbPerM(25e3, 20.0, 50.0, 101.325) == Approx(0.73).margin(0.01));
  // Frequency dependent across a 28-45 kHz band: from 0.86 to 1.49 dB/m.
  CHECK(AirAbsorptionIso9613DbPerM(28e3, 20.0, 50.0, 101.325) == Approx(0.86).margin(0.01));
  CHECK(AirAbsorptionIso9613DbPerM(45e3, 20.0, 50.0, 101.325) == Approx(1.49).margin(0.01));
}

TEST_CASE("ISO 9613-1 at other temperatures, humidities and pressures, and the nitrogen term") {
  for (double t : {0.0, 10.0, 30.0}) {
    for (double rh : {10.0, 50.0, 90.0}) {
      for (double p : {90.0, 101.325}) {
        for (double f : {500.0, 25e3, 40e3, 60e3, 120e3}) {
          const IsoTerms ref = IsoReference(f, t, rh, p);
          INFO("t " << t << " rh " << rh << " p " << p << " f " << f);
          CHECK(AirAbsorptionIso9613DbPerM(f, t, rh, p) ==
                Approx(ref.classical + ref.oxygen + ref.nitrogen).epsilon(1e-12));
          const NitrogenRelaxation n = Iso9613NitrogenRelaxation(t, rh, p);
          CHECK(n.relaxation_frequency_hz == Approx(ref.fr_n).epsilon(1e-12));
          CHECK(n.limit_db_per_m * f * f / (n.relaxation_frequency_hz * n.relaxation_frequency_hz + f * f) ==
                Approx(ref.nitrogen).epsilon(1e-12));
        }
      }
    }
  }
  // Drier and colder air absorbs 40 kHz differently: the oxygen relaxation moves (sanity of trends).
  CHECK(AirAbsorptionIso9613DbPerM(40e3, 20, 10, 101.325) !=
        Approx(AirAbsorptionIso9613DbPerM(40e3, 20, 50, 101.325)));
}

TEST_CASE("Medium: Cramer by default, override, absorption switch") {
  MediumOptions o;
  Medium m(o);
  CHECK(m.speed_of_sound_m_s() == Approx(343.99).margin(0.01));
  CHECK(m.absorption_db_per_m(40e3) == Approx(1.318).margin(0.0015));
  CHECK(m.AbsorptionFactor(40e3, 10.0) == Approx(std::pow(10.0, -m.absorption_db_per_m(40e3) * 10 / 20)));
  o.speed_of_sound_m_s = 340.0;
  o.air_absorption = AirAbsorption::kNone;
  Medium m2(o);
  CHECK(m2.speed_of_sound_m_s() == 340.0);
  CHECK(m2.absorption_db_per_m(40e3) == 0.0);
  CHECK(m2.AbsorptionFactor(40e3, 10.0) == 1.0);
}

TEST_CASE("MediumOptions refuses every invalid value") {
  std::string error;
  auto refused = [&](auto mutate) {
    MediumOptions o;
    mutate(o);
    error.clear();
    const bool ok = o.IsValid(&error);
    INFO(error);
    CHECK_THROWS_AS(Medium(o), UpsimError);
    return !ok && !error.empty();
  };
  CHECK(MediumOptions().IsValid(&error));
  CHECK(refused([](MediumOptions& o) { o.temperature_c = NAN; }));
  CHECK(refused([](MediumOptions& o) { o.temperature_c = 80; }));
  CHECK(refused([](MediumOptions& o) { o.temperature_c = -40; }));
  CHECK(refused([](MediumOptions& o) { o.relative_humidity_pct = -1; }));
  CHECK(refused([](MediumOptions& o) { o.relative_humidity_pct = 101; }));
  CHECK(refused([](MediumOptions& o) { o.relative_humidity_pct = INFINITY; }));
  CHECK(refused([](MediumOptions& o) { o.pressure_kpa = 0; }));
  CHECK(refused([](MediumOptions& o) { o.pressure_kpa = NAN; }));
  CHECK(refused([](MediumOptions& o) { o.speed_of_sound_m_s = -343; }));
  CHECK(refused([](MediumOptions& o) { o.speed_of_sound_m_s = 5; }));
  CHECK(refused([](MediumOptions& o) { o.speed_of_sound_m_s = INFINITY; }));
  CHECK(refused([](MediumOptions& o) { o.air_absorption = static_cast<AirAbsorption>(7); }));
}
