// Physical constants and unit conversions shared by every module.
//
// Conventions (stated once, here, for the whole of upsim):
//   * SI units everywhere: metres, seconds, hertz, pascal, kelvin only where a
//     formula says so (temperatures at API boundaries are in degrees Celsius and
//     named *_c). Names carry their unit: delay_s, distance_m, level_db.
//   * t = 0 is the emission instant of the scene; every delay is measured from
//     it, and no module adds a hidden latency.
//   * Decibels: level_db = 20 log10(amplitude ratio) for pressures and voltages,
//     10 log10(ratio) for energies and powers. The helpers below say which.
#pragma once

#include <cmath>
#include <numbers>

namespace upsim {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr double kZeroCelsiusInKelvin = 273.15;
inline constexpr double kStandardPressurePa = 101325.0;
inline constexpr double kReferencePressurePa = 20e-6;  // 0 dB SPL

// Amplitude (pressure, voltage) ratio <-> dB: 20 log10.
inline double AmplitudeToDb(double ratio) { return 20.0 * std::log10(ratio); }
inline double DbToAmplitude(double level_db) { return std::pow(10.0, level_db / 20.0); }
// Energy or power ratio <-> dB: 10 log10.
inline double PowerToDb(double ratio) { return 10.0 * std::log10(ratio); }
inline double DbToPower(double level_db) { return std::pow(10.0, level_db / 10.0); }

inline double CelsiusToKelvin(double t_c) { return t_c + kZeroCelsiusInKelvin; }

}  // namespace upsim
