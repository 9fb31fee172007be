// Scene: what a scene file says, as plain engine structs, checked and with every value's line.
//
// A scene is one YAML file (schema `upsim: 1`); its keys, units, ranges and defaults are the key
// table of engine/keys.h, rendered as scenes/README.md. Reading is two steps:
//
//   SceneDocument doc;  Diagnostics diags;  Scene scene;
//   if (ReadSceneDocument(path, &doc, &diags) && ParseScene(doc, &scene, &diags)) { ... }
//   std::cerr << diags.Format();     // every error at once, "file:line: key = value: rule"
//
// ParseScene fills every optional key from the table's default, then checks every rule (the
// table's per-key rules and the cross-key rules of SceneRules()), reporting ALL errors; it returns
// true only when there are none. It does not look into `sweep:` (ExpandSweep in engine/sweep.h
// does) and it never throws. The structs hold what the file says, in SI units with the unit in
// every name, plus a few values resolved from it (marked "resolved"): the module options
// (waveforms, acoustics, positioning) are made from them by the engine, which can report a
// module-level error at any key path with Scene::ReportError().
//
// Conventions: positions in the room frame of engine/core/geometry.h (the room spans
// [0, size_m]); walls in the order x0, x1, y0, y1, z0, z1; t = 0 is the emission instant of the
// scene (each transmitter starts at its start_s).
#pragma once

#include <array>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "engine/core/geometry.h"
#include "engine/diagnostics.h"

namespace upsim::engine {

// ---------------------------------------------------------------------------------------------
// The document.

struct SceneDocument {
  std::string path;  // as given (messages print it as is)
  std::string text;  // verbatim file content (recorded in the HDF5 file)
  YAML::Node root;   // parsed from text; sweep points replace nodes in a re-parsed copy
  // Set by ApplySweepPoint: overridden key path -> line of the sweep value that replaced it, so
  // that an error in a swept value points at the sweep entry (values generated from
  // {start, stop, count} have no line of their own).
  std::map<std::string, int> override_lines;
};

// Reads and parses a file. False (with an error naming the file, and the parser's line) for a
// missing or unreadable file, an empty file (nothing but blanks and comments), YAML that does not
// parse, or a document that is not a block of keys.
bool ReadSceneDocument(const std::string& path, SceneDocument* doc, Diagnostics* diags);
// The same from text held in memory (path is only used in messages).
bool ReadSceneText(const std::string& path, const std::string& text, SceneDocument* doc, Diagnostics* diags);

// ---------------------------------------------------------------------------------------------
// Parts of a scene. Defaults are those of the key table (engine/keys.h), applied by ParseScene.

enum class AirAbsorption { kIso9613, kNone };

struct MediumSpec {
  double temperature_c = 20;
  double relative_humidity_pct = 50;
  double pressure_kpa = 101.325;
  std::optional<double> speed_of_sound_m_s;  // set: overrides Cramer (1993)
  AirAbsorption air_absorption = AirAbsorption::kIso9613;
  // Resolved: the override, or Cramer's formula at the stated conditions (CO2 314 ppm). Used by
  // the scene checks (default duration, image counts); acoustics::Medium is the reference.
  double resolved_speed_of_sound_m_s = 0;
};

struct RoomSpec {
  Vec3 size_m = Vec3::Zero();
  std::array<double, kWallCount> reflection{};  // pressure reflection coefficient beta per wall
  Box box() const { return Box{size_m}; }
};

enum class PropagationModel { kImageSource, kDirect };

struct PropagationSpec {
  PropagationModel model = PropagationModel::kImageSource;
  int max_order = -1;  // -1: every image arriving within duration_s
};

// Where a transducer is. kFixed has one position; kList and kGrid are places the experiment visits
// (each with every trial); kRandom draws uniformly in [min_m, max_m] per trial; kTrajectory visits
// positions_m in order across trials (trial t at positions_m[t mod n]).
enum class PlacementType { kFixed, kList, kGrid, kRandom, kTrajectory };

struct PlacementSpec {
  PlacementType type = PlacementType::kFixed;
  std::vector<Vec3> positions_m;  // kFixed (one), kList, kTrajectory, kGrid (expanded, x fastest)
  Vec3 min_m = Vec3::Zero();      // kGrid, kRandom
  Vec3 max_m = Vec3::Zero();
  std::array<int, 3> counts{1, 1, 1};  // kGrid: points per axis (1: min_m only)
};

struct TransmitterSpec {
  std::string id;
  PlacementSpec placement;
  Vec3 position_m = Vec3::Zero();  // resolved: the fixed position, or the first/central one
  std::string transducer = "ideal";
  std::optional<Vec3> facing;           // unset: omnidirectional
  std::optional<double> source_level_db;  // dB SPL at 0.3 m
  // Resolved (from the transmitter or from access:): the waveform name, the member/sub-band/
  // pattern index the access scheme gives it (-1 without access:), and the start time.
  std::string waveform;
  int access_index = -1;
  double start_s = 0;
};

struct FeedthroughSpec {  // Pullano's "pulse": the drive coupled electrically into the receiver
  bool enabled = false;
  double gain = 0;     // record units per drive unit
  double delay_s = 0;  // after each transmitter's start_s
};

struct ReceiverSpec {
  std::string id;
  PlacementSpec placement;
  Vec3 position_m = Vec3::Zero();  // resolved, as for transmitters
  std::string transducer = "ideal";
  std::optional<Vec3> facing;
  std::optional<double> sensitivity_db;  // dB re 1 V/Pa
  FeedthroughSpec feedthrough;
};

enum class ReflectorType { kPlane, kPoint };

struct ReflectorSpec {  // pulse-echo target (Laureti, Pullano)
  std::string id;
  ReflectorType type = ReflectorType::kPlane;
  Vec3 position_m = Vec3::Zero();   // a point of the plane, or the point scatterer
  Vec3 normal = Vec3::UnitX();      // kPlane (normalised)
  double reflection = 1;            // pressure reflection coefficient
};

enum class WaveformType { kChirp, kFmcw, kToneBurst, kOrthogonalChirp, kFhss, kSamples };
enum class Taper { kNone, kTukey, kHann };
enum class SweepLaw { kLinear, kExponential, kHyperbolic };  // in the order of the key table's choices

// One entry of `waveforms:`. Only the fields of its type are meaningful (the others keep these
// initial values).
struct WaveformSpec {
  std::string name;
  WaveformType type = WaveformType::kChirp;
  double amplitude = 1;
  Taper taper = Taper::kNone;
  double taper_ratio = 0.1;  // kTukey: tapered fraction of the duration (both ends together)
  // chirp, fmcw, orthogonal_chirp
  double f_start_hz = 0, f_stop_hz = 0, duration_s = 0;
  SweepLaw law = SweepLaw::kLinear;
  int n_periods = 2;  // fmcw
  int n_members = 1, member = 0;  // orthogonal_chirp: M and i (0..M-1)
  // tone_burst
  double frequency_hz = 0;
  int n_cycles = 0;
  // fhss
  double f_low_hz = 0, slot_spacing_hz = 0, hop_duration_s = 0;
  int n_slots = 0, n_hops = 0;
  std::vector<int> pattern;  // slot per hop; empty: derived from user
  int user = 0;
  // samples
  std::string file;           // as written
  std::string resolved_file;  // resolved: beside the scene, else under the data dir
  std::string dataset;        // HDF5 files
  std::optional<double> max_frequency_hz;  // stated highest frequency of the samples
  // Resolved from the parameters: highest frequency the waveform occupies (Hz) and its length
  // (s; 0 when not known before reading the file, HDF5 samples).
  double top_frequency_hz = 0;
  double emission_duration_s = 0;
};

enum class AccessScheme { kSimultaneous, kTdm, kFdm, kOrthogonalChirp, kFhss };

struct AccessSpec {
  bool enabled = false;
  AccessScheme scheme = AccessScheme::kSimultaneous;
  std::string waveform;  // the base design
  double slot_s = 0;     // resolved: as written, or the default (see the key table)
};

enum class NoiseMode { kNone, kSnr, kStd };
enum class SnrReference { kRecord, kEmission };

struct NoiseSpec {
  NoiseMode mode = NoiseMode::kNone;
  double snr_db = 0;
  SnrReference reference = SnrReference::kRecord;
  double std = 0;
  double jitter_s = 0;  // std of the transmission-acquisition timing jitter (Pullano)
};

struct MultipathSpec {  // Khyam's random echoes, drawn anew each trial
  bool enabled = false;
  int count = 0;
  double reflection = 0;
  double min_separation_s = 0;
  double max_excess_delay_s = 0;
};

enum class EstimatorType { kThreshold, kXcorr, kPhaseMvs, kFmcw, kTemplateXcorr };
enum class Refine { kNone, kParabolic };
enum class ThresholdMode { kNoiseFloor, kPeakFraction };
enum class Detector { kRectified, kEnvelope };
enum class CorrelationReference { kEmission, kFiltered };

// One entry of `estimators:`. Only the fields of its type are meaningful.
struct EstimatorSpec {
  std::string name;
  EstimatorType type = EstimatorType::kXcorr;
  double blanking_s = 0;              // all types: smallest TOF searched
  std::optional<double> max_tof_s;    // all types: largest TOF searched (unset: the record)
  // threshold
  double level = 5;
  double noise_window_s = 0.001;  // threshold: leading noise-only part of the record
  ThresholdMode level_mode = ThresholdMode::kNoiseFloor;
  Detector detector = Detector::kEnvelope;
  // xcorr, phase_mvs, fmcw, template_xcorr
  Refine refine = Refine::kParabolic;
  std::optional<double> earliest_peak;  // xcorr, phase_mvs
  CorrelationReference reference = CorrelationReference::kEmission;
  bool envelope = false;
  double band_loss = 1e-3;  // xcorr, phase_mvs (its coarse stage): positioning/tof_xcorr.h step 2
  // phase_mvs
  int window_samples = 400;
  // fmcw
  double lowpass_factor = 1.15;
  int zero_pad = 1;
  double reference_shift_s = 0;
  // template_xcorr
  double template_distance_m = 0;
};

enum class Architecture { kPassive, kActive, kRangeOnly };
enum class Loss { kNone, kHuber, kCauchy };
enum class Mirror { kInside, kAbove, kBelow };
enum class PositioningMethod { kToa, kTdoa };

struct PositioningSpec {
  Architecture architecture = Architecture::kRangeOnly;
  PositioningMethod method = PositioningMethod::kToa;
  Loss loss = Loss::kNone;
  double loss_scale_m = 0.01;
  Mirror mirror = Mirror::kInside;
};

struct LimitsSpec {
  std::int64_t max_images = 5000000;
  std::int64_t max_record_samples = 50000000;
  double max_memory_mb = 2048;
};

enum class SweepMode { kNone, kGrid, kZip };

// What sweep: declares (ExpandSweep checks and expands it).
struct SweepSpec {
  SweepMode mode = SweepMode::kNone;
  std::vector<std::string> keys;  // in file order
};

// A known transducer: "ideal" or data/transducers/<name>.txt, with what the file states.
struct TransducerInfo {
  std::string name;
  std::string path;                // empty for "ideal"
  double center_frequency_hz = 0;  // 0: not stated
  double upper_frequency_hz = 0;   // 0: not stated; else upper_frequency_hz, or centre + bandwidth / 2
  // Only the centre enters the sample-rate rule (see SceneRules()).
};

// Sizes the scene implies, compared with limits: by ParseScene.
struct SceneBudget {
  double images_per_pair = 0;      // estimated image sources per transmitter-receiver pair
  double total_images = 0;         // per geometry: images_per_pair x transmitters x receivers
  std::int64_t record_samples = 0; // per receiver record: ceil(duration_s x sample_rate_hz)
  double memory_mb = 0;            // estimate (see SceneRules())
};

// Where each value came from: key path -> line and the value as written.
struct SourceSpot {
  int line = 0;
  std::string value;
};

struct SceneSource {
  std::string file;
  std::map<std::string, SourceSpot> spots;  // every key path of the file (defaults have none)
  // The spot of a key path, or of its nearest ancestor that has one (line 0 if none).
  SourceSpot Find(const std::string& key_path) const;
};

// ---------------------------------------------------------------------------------------------
// The scene.

struct Scene {
  int schema_version = 1;
  std::string name;
  double sample_rate_hz = 0;
  double duration_s = 0;       // resolved: as written, or the default (see duration_auto)
  bool duration_auto = false;  // true when duration_s was not written
  MediumSpec medium;
  RoomSpec room;
  PropagationSpec propagation;
  std::vector<TransmitterSpec> transmitters;
  std::vector<ReceiverSpec> receivers;
  std::vector<ReflectorSpec> reflectors;
  std::map<std::string, WaveformSpec> waveforms;
  std::vector<std::string> waveform_order;  // names in file order
  AccessSpec access;
  NoiseSpec noise;
  MultipathSpec multipath;
  std::vector<EstimatorSpec> estimators;
  PositioningSpec positioning;
  std::int64_t trials = 100;
  std::uint64_t seed = 1;
  SweepSpec sweep;
  LimitsSpec limits;
  std::map<std::string, TransducerInfo> transducers;  // every known transducer (ideal + data dir)
  SceneBudget budget;
  SceneSource source;

  // Reports an error at a key path with its file:line and the value as written, e.g. from a
  // module's IsValid(): scene.ReportError("waveforms.base.f_stop_hz", error, &diags). Paths not
  // written in the file (defaults) get the line of their nearest written ancestor.
  void ReportError(const std::string& key_path, const std::string& rule, Diagnostics* diags) const;
  // The transmitter/receiver index of an id, or -1.
  int TransmitterIndex(const std::string& id) const;
  int ReceiverIndex(const std::string& id) const;
};

struct ParseOptions {
  // Folder holding transducers/<name>.txt (and waveform sample files); empty: the source tree's
  // data/ (UPSIM_SOURCE_DIR/data).
  std::string data_dir;
};

// Fills *scene from a document and checks every rule; false when any error was reported.
bool ParseScene(const SceneDocument& doc, Scene* scene, Diagnostics* diags,
                const ParseOptions& options = {});

// `upsim validate`: reads, expands the sweep, parses and checks every sweep point. Prints a
// one-line summary and returns 0, or prints every error (one per line, in line order; an error at
// a swept key names its sweep point, errors shared by all points are printed once) and returns 2.
// Never throws.
int ValidateSceneFile(const std::string& path, const std::string& data_dir, std::ostream& out);

// Constants of the rules, stated once.
inline constexpr double kMinWallDistanceM = 0.001;          // transducers, reflectors: from every wall
inline constexpr double kMinTransducerSeparationM = 0.001;  // transmitter-receiver distance
inline constexpr double kDefaultDurationMarginS = 0.001;    // added to the default duration_s


}  // namespace upsim::engine
