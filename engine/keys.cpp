#include "engine/keys.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

namespace upsim::engine {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KeyRange Closed(double a, double b) { return KeyRange{a, b, false, false}; }
KeyRange Positive() { return KeyRange{0, kInf, true, false}; }
KeyRange NonNegative() { return KeyRange{0, kInf, false, false}; }
KeyRange AtLeast(double a) { return KeyRange{a, kInf, false, false}; }
KeyRange Any() { return KeyRange{}; }
KeyRange Fraction() { return Closed(0, 1); }
KeyRange OpenFraction() { return KeyRange{0, 1, true, false}; }

// Small builder so that the table below reads as a table.
struct Row {
  KeySpec s;
  Row(std::string path, KeyType type) {
    s.path = std::move(path);
    s.type = type;
  }
  Row& Unit(std::string u) { s.unit = std::move(u); return *this; }
  Row& Range(KeyRange r) { s.range = r; return *this; }
  Row& Required() { s.required = true; return *this; }
  Row& Default(std::string yaml) { s.default_yaml = std::move(yaml); return *this; }
  Row& DefaultText(std::string text) { s.default_text = std::move(text); return *this; }
  Row& Choices(std::vector<std::string> c) { s.choices = std::move(c); return *this; }
  Row& When(std::vector<std::string> w) { s.when = std::move(w); return *this; }
  Row& NotSweepable() { s.sweepable = false; return *this; }
  Row& Meaning(std::string m) { s.meaning = std::move(m); return *this; }
};

void AddPlacementKeys(std::vector<KeySpec>* t, const std::string& p, const std::string& what) {
  auto add = [&](Row r) { t->push_back(r.s); };
  add(Row(p + "[].position_m", KeyType::kVec3).Unit("m").Range(Any())
          .DefaultText("required unless `placement:` is given")
          .Meaning("Fixed position of the " + what + " in the room frame (the room spans [0, size_m]). "
                   "Give either position_m or placement."));
  add(Row(p + "[].placement", KeyType::kMap)
          .Meaning("Where the " + what + " is when it is what the experiment locates (receivers in the passive "
                   "architecture, transmitters in the active one): a list or grid of places each visited "
                   "with every trial, a random position per trial, or a trajectory visited in order across "
                   "trials (trial t at positions_m[t mod n])."));
  add(Row(p + "[].placement.type", KeyType::kEnum).Choices({"fixed", "list", "grid", "random", "trajectory"})
          .Required().Meaning("How the position is chosen."));
  add(Row(p + "[].placement.position_m", KeyType::kVec3).Unit("m").Required().When({"fixed"})
          .Meaning("The one position."));
  add(Row(p + "[].placement.positions_m", KeyType::kVec3List).Unit("m").Required().When({"list", "trajectory"})
          .Meaning("The positions, in the order visited."));
  add(Row(p + "[].placement.min_m", KeyType::kVec3).Unit("m").Required().When({"grid", "random"})
          .Meaning("Lower corner of the box (grid: first grid point)."));
  add(Row(p + "[].placement.max_m", KeyType::kVec3).Unit("m").Required().When({"grid", "random"})
          .Meaning("Upper corner of the box (grid: last grid point)."));
  add(Row(p + "[].placement.counts", KeyType::kIntegerList).Range(AtLeast(1)).Required().When({"grid"})
          .Meaning("Grid points along x, y and z (three whole numbers; 1 puts that axis at min_m). Points are "
                   "visited with x varying fastest."));
}

std::vector<KeySpec> BuildTable() {
  std::vector<KeySpec> t;
  auto add = [&](Row r) { t.push_back(r.s); };

  // Top level.
  add(Row("upsim", KeyType::kInteger).Range(Closed(1, 1)).Required().NotSweepable()
          .Meaning("Schema version of the scene file. 1 is the only version."));
  add(Row("name", KeyType::kString).DefaultText("the file name without its extension")
          .Meaning("Name of the scene, recorded in the output."));
  add(Row("sample_rate_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).Required()
          .Meaning("Sample rate of every emission and record. At least twice the highest frequency any model "
                   "of the scene needs (see the rules)."));
  add(Row("duration_s", KeyType::kNumber).Unit("s").Range(Positive())
          .DefaultText("latest emission end + room diagonal / c + 1 ms (see the rules)")
          .Meaning("Length of each receiver record, from t = 0 (the emission instant of the scene). Also the "
                   "arrival-time truncation of the image-source model."));

  // Medium.
  add(Row("medium", KeyType::kMap).Meaning("The air: speed of sound and absorption."));
  add(Row("medium.temperature_c", KeyType::kNumber).Unit("degC").Range(Closed(-20, 50)).Default("20")
          .Meaning("Air temperature. Speed of sound from Cramer (1993), fitted on 0-30 degC."));
  add(Row("medium.relative_humidity_pct", KeyType::kNumber).Unit("%").Range(Closed(0, 100)).Default("50")
          .Meaning("Relative humidity (Cramer's speed, ISO 9613-1 absorption)."));
  add(Row("medium.pressure_kpa", KeyType::kNumber).Unit("kPa").Range(Closed(50, 120)).Default("101.325")
          .Meaning("Static pressure (Cramer's formula is fitted on 75-102 kPa)."));
  add(Row("medium.speed_of_sound_m_s", KeyType::kNumber).Unit("m/s").Range(Closed(100, 2000))
          .DefaultText("Cramer (1993) from the three keys above")
          .Meaning("Overrides the speed of sound of the formula."));
  add(Row("medium.air_absorption", KeyType::kEnum).Choices({"iso9613", "none"}).Default("iso9613")
          .Meaning("Atmospheric absorption along each path: ISO 9613-1 as a function of frequency (across the "
                   "band of every path), or none."));

  // Room.
  add(Row("room", KeyType::kMap).Required().Meaning("The shoebox room, from (0, 0, 0) to size_m."));
  add(Row("room.size_m", KeyType::kVec3).Unit("m").Range(Positive()).Required()
          .Meaning("Lengths along x, y and z (each > 0)."));
  add(Row("room.reflection", KeyType::kNumberOrSix).Range(Fraction()).Default("0")
          .Meaning("Pressure reflection coefficient beta of the walls: one value for all, or six in the wall "
                   "order [x0, x1, y0, y1, z0, z1]. Energy absorption is 1 - beta^2; 0 is anechoic."));

  // Propagation.
  add(Row("propagation", KeyType::kMap).Meaning("The room model."));
  add(Row("propagation.model", KeyType::kEnum).Choices({"image_source", "direct"}).Default("image_source")
          .Meaning("image_source: Allen and Berkley's image sources of the shoebox; direct: the direct path only."));
  add(Row("propagation.max_order", KeyType::kInteger).Range(AtLeast(-1)).Default("-1")
          .Meaning("Largest number of reflections per path; -1: every image arriving within duration_s. The "
                   "model truncates by order and by arrival time, whichever comes first."));

  // Transmitters.
  add(Row("transmitters", KeyType::kList).Required().Meaning("The emitters, at least one."));
  add(Row("transmitters[].id", KeyType::kString).Required()
          .Meaning("Unique name (among transmitters, receivers and reflectors)."));
  AddPlacementKeys(&t, "transmitters", "transmitter");
  add(Row("transmitters[].transducer", KeyType::kString).Default("ideal")
          .Meaning("Band model: `ideal` (flat) or a file data/transducers/<name>.txt."));
  add(Row("transmitters[].facing", KeyType::kVec3).Range(Any()).DefaultText("none: omnidirectional")
          .Meaning("Direction of the main axis (any length but zero) for the transducer's directivity."));
  add(Row("transmitters[].waveform", KeyType::kString).DefaultText("required unless `access:` is given")
          .Meaning("Name of the emission under `waveforms:`. With `access:` the access scheme assigns it."));
  add(Row("transmitters[].start_s", KeyType::kNumber).Unit("s").Range(NonNegative()).Default("0")
          .Meaning("Emission start. With `access:` the access scheme assigns it."));
  add(Row("transmitters[].source_level_db", KeyType::kNumber).Unit("dB SPL").Range(Any())
          .DefaultText("none: records in pressure units of the emission")
          .Meaning("Source level at 0.3 m on axis, so that records can be in pascal or volts."));

  // Receivers.
  add(Row("receivers", KeyType::kList).Required().Meaning("The microphones, at least one."));
  add(Row("receivers[].id", KeyType::kString).Required()
          .Meaning("Unique name (among transmitters, receivers and reflectors)."));
  AddPlacementKeys(&t, "receivers", "receiver");
  add(Row("receivers[].transducer", KeyType::kString).Default("ideal")
          .Meaning("Band model: `ideal` (flat) or a file data/transducers/<name>.txt."));
  add(Row("receivers[].facing", KeyType::kVec3).Range(Any()).DefaultText("none: omnidirectional")
          .Meaning("Direction of the main axis (any length but zero) for the transducer's directivity."));
  add(Row("receivers[].sensitivity_db", KeyType::kNumber).Unit("dB re 1 V/Pa").Range(Any())
          .DefaultText("none: records in pascal")
          .Meaning("Receiver sensitivity, so that records are in volts."));
  add(Row("receivers[].feedthrough", KeyType::kMap)
          .Meaning("Pullano's \"pulse\": each transmitter's drive signal coupled electrically into this "
                   "receiver's record, scaled by gain and delayed by delay_s after the transmitter's start_s."));
  add(Row("receivers[].feedthrough.gain", KeyType::kNumber).Range(Any()).Required()
          .Meaning("Record units per unit of the drive signal."));
  add(Row("receivers[].feedthrough.delay_s", KeyType::kNumber).Unit("s").Range(NonNegative()).Default("0")
          .Meaning("Electrical delay of the coupling."));

  // Reflectors.
  add(Row("reflectors", KeyType::kList)
          .Meaning("Pulse-echo targets besides the room (Laureti, Pullano): the record holds the direct "
                   "crosstalk and the echo."));
  add(Row("reflectors[].id", KeyType::kString).Required()
          .Meaning("Unique name (among transmitters, receivers and reflectors)."));
  add(Row("reflectors[].type", KeyType::kEnum).Choices({"plane", "point"}).Default("plane")
          .Meaning("plane: an infinite plane (one mirror image); point: a point scatterer."));
  add(Row("reflectors[].position_m", KeyType::kVec3).Unit("m").Required()
          .Meaning("A point of the plane, or the scatterer."));
  add(Row("reflectors[].normal", KeyType::kVec3).Required().When({"plane"})
          .Meaning("Normal of the plane (any length but zero)."));
  add(Row("reflectors[].reflection", KeyType::kNumber).Range(Fraction()).Default("1")
          .Meaning("Pressure reflection coefficient (point: amplitude at 1 m relative to the incident wave)."));

  // Waveforms.
  const std::vector<std::string> kSynth = {"chirp", "fmcw", "tone_burst", "orthogonal_chirp", "fhss"};
  const std::vector<std::string> kSweeps = {"chirp", "fmcw", "orthogonal_chirp"};
  add(Row("waveforms", KeyType::kNamedMap)
          .Meaning("Emissions by name (letters, digits, `_`, `-`), referenced by `transmitters[].waveform` "
                   "and `access.waveform`."));
  add(Row("waveforms.*", KeyType::kMap).Meaning("One emission; its keys depend on its type."));
  add(Row("waveforms.*.type", KeyType::kEnum)
          .Choices({"chirp", "fmcw", "tone_burst", "orthogonal_chirp", "fhss", "samples"}).Required()
          .Meaning("chirp: linear (or exponential) sweep (Laureti eq. 2-5); fmcw: the chirp repeated without "
                   "gaps; tone_burst: n cycles of a sine (Pullano); orthogonal_chirp: member i of Khyam's set "
                   "(section 4); fhss: frequency hopping (Saad III-A); samples: read from a file."));
  add(Row("waveforms.*.amplitude", KeyType::kNumber).Range(Positive()).Default("1")
          .Meaning("Peak amplitude of the drive signal."));
  add(Row("waveforms.*.taper", KeyType::kEnum).Choices({"none", "tukey", "hann"}).Default("none").When(kSynth)
          .Meaning("Amplitude window (fhss: per hop)."));
  add(Row("waveforms.*.taper_ratio", KeyType::kNumber).Range(OpenFraction()).Default("0.1").When(kSynth)
          .Meaning("Tukey window: tapered fraction of the duration, both ends together."));
  add(Row("waveforms.*.f_start_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).Required().When(kSweeps)
          .Meaning("Frequency at the start of the sweep."));
  add(Row("waveforms.*.f_stop_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).Required().When(kSweeps)
          .Meaning("Frequency at the end of the sweep."));
  add(Row("waveforms.*.duration_s", KeyType::kNumber).Unit("s").Range(Positive()).Required().When(kSweeps)
          .Meaning("Sweep length: the chirp; one period of fmcw; the base chirp of orthogonal_chirp (whose "
                   "members last n_members times as long)."));
  add(Row("waveforms.*.law", KeyType::kEnum).Choices({"linear", "exponential", "hyperbolic"}).Default("linear")
          .When({"chirp", "fmcw"}).Meaning("Sweep law of the instantaneous frequency (waveforms/waveform.h gives each law's formula)."));
  add(Row("waveforms.*.n_periods", KeyType::kInteger).Range(AtLeast(2)).Default("2").When({"fmcw"})
          .Meaning("Periods of the chirp, without gaps (Laureti 3.3)."));
  add(Row("waveforms.*.n_members", KeyType::kInteger).Range(AtLeast(1)).Required().When({"orthogonal_chirp"})
          .Meaning("Size M of the orthogonal set (Khyam eq. 6-9)."));
  add(Row("waveforms.*.member", KeyType::kInteger).Range(AtLeast(0)).Default("0").When({"orthogonal_chirp"})
          .Meaning("Index i of this member, 0 .. n_members - 1."));
  add(Row("waveforms.*.frequency_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).Required()
          .When({"tone_burst"}).Meaning("Frequency of the sine."));
  add(Row("waveforms.*.n_cycles", KeyType::kInteger).Range(AtLeast(1)).Required().When({"tone_burst"})
          .Meaning("Cycles in the burst (Pullano: 5, 10, 15)."));
  add(Row("waveforms.*.f_low_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).Required().When({"fhss"})
          .Meaning("Bottom of the hopping band: slot 0 (the slots span f_low_hz to f_low_hz + n_slots x "
                   "slot_spacing_hz)."));
  add(Row("waveforms.*.slot_spacing_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).Required().When({"fhss"})
          .Meaning("Spacing of the slots."));
  add(Row("waveforms.*.n_slots", KeyType::kInteger).Range(AtLeast(1)).Required().When({"fhss"})
          .Meaning("Number of frequency slots (Saad: 16)."));
  add(Row("waveforms.*.n_hops", KeyType::kInteger).Range(AtLeast(1)).Required().When({"fhss"})
          .Meaning("Number of hops (Saad: 16)."));
  add(Row("waveforms.*.hop_duration_s", KeyType::kNumber).Unit("s").Range(Positive()).Required().When({"fhss"})
          .Meaning("Length of each hop (Saad: 2.2 ms)."));
  add(Row("waveforms.*.pattern", KeyType::kIntegerList).Range(AtLeast(0)).When({"fhss"})
          .DefaultText("derived from `user`")
          .Meaning("Slot of each hop (n_hops entries, each 0 .. n_slots - 1)."));
  add(Row("waveforms.*.user", KeyType::kInteger).Range(AtLeast(0)).Default("0").When({"fhss"})
          .Meaning("User index (0 .. n_slots - 1) the hop pattern is derived from when no pattern is given; "
                   "different users' patterns never share a slot in the same hop."));
  add(Row("waveforms.*.file", KeyType::kString).Required().When({"samples"})
          .Meaning("Text file (one sample per line) or HDF5 file, beside the scene or under data/, at "
                   "sample_rate_hz."));
  add(Row("waveforms.*.dataset", KeyType::kString).When({"samples"}).DefaultText("none (text file)")
          .Meaning("Dataset path inside an HDF5 file."));
  add(Row("waveforms.*.max_frequency_hz", KeyType::kNumber).Unit("Hz").Range(Positive()).When({"samples"})
          .DefaultText("none: not checked against the sample rate")
          .Meaning("Highest frequency the samples hold, for the sample-rate rule."));

  // Access.
  add(Row("access", KeyType::kMap)
          .Meaning("Assigns waveforms and start times to all transmitters from one base design, in scene order "
                   "(Khyam Table 2). Without it each transmitter names its own waveform and start_s."));
  add(Row("access.scheme", KeyType::kEnum).Choices({"simultaneous", "tdm", "fdm", "orthogonal_chirp", "fhss"})
          .Required()
          .Meaning("simultaneous: same waveform, all at once; tdm: same waveform, transmitter i at i x slot_s; "
                   "fdm: the base chirp's band split into equal sub-bands, one each, all at once; "
                   "orthogonal_chirp: member i of the set built on the base chirp (M = transmitters), all at "
                   "once; fhss: pattern of user i, all at once."));
  add(Row("access.waveform", KeyType::kString).Required()
          .Meaning("The base design under `waveforms:` (a chirp for fdm and orthogonal_chirp; fhss for fhss)."));
  add(Row("access.slot_s", KeyType::kNumber).Unit("s").Range(Positive())
          .DefaultText("base emission length + room diagonal / c + 1 ms")
          .Meaning("TDM slot length (used by tdm only; may stay when sweeping access.scheme)."));

  // Noise.
  add(Row("noise", KeyType::kMap)
          .Meaning("White Gaussian noise added to each receiver's record, by snr_db or std (one of them), and "
                   "timing jitter."));
  add(Row("noise.snr_db", KeyType::kNumber).Unit("dB").Range(Any()).DefaultText("none")
          .Meaning("Signal-to-noise ratio, 10 log10 of energies, with the reference below."));
  add(Row("noise.reference", KeyType::kEnum).Choices({"record", "emission"}).Default("record")
          .Meaning("record: energy of the noise-free record over that of the noise record (Laureti); emission: "
                   "the same over the samples where the direct arrival is."));
  add(Row("noise.std", KeyType::kNumber).Range(NonNegative()).DefaultText("none")
          .Meaning("Absolute noise standard deviation, in the units of the records."));
  add(Row("noise.jitter_s", KeyType::kNumber).Unit("s").Range(NonNegative()).Default("0")
          .Meaning("Standard deviation of a random shift of each record against the emission per trial (the "
                   "transmission-acquisition jitter Pullano's template removes)."));

  // Multipath.
  add(Row("multipath", KeyType::kMap)
          .Meaning("Random echoes besides the room, drawn anew each trial (Khyam)."));
  add(Row("multipath.model", KeyType::kEnum).Choices({"random_echoes"}).Default("random_echoes")
          .Meaning("random_echoes: count delayed, scaled copies of each direct arrival."));
  add(Row("multipath.count", KeyType::kInteger).Range(AtLeast(0)).Required().Meaning("Echoes per link (Khyam: 6)."));
  add(Row("multipath.reflection", KeyType::kNumber).Range(Fraction()).Required()
          .Meaning("Amplitude of each echo relative to the direct path (Khyam: 0.7)."));
  add(Row("multipath.min_separation_s", KeyType::kNumber).Unit("s").Range(NonNegative()).Default("0")
          .Meaning("Least delay between echoes and from the direct path (e.g. 1/B)."));
  add(Row("multipath.max_excess_delay_s", KeyType::kNumber).Unit("s").Range(Positive()).Required()
          .Meaning("Echoes arrive uniformly up to this long after the direct path."));

  // Estimators.
  const std::vector<std::string> kCorr = {"xcorr", "phase_mvs", "template_xcorr"};
  add(Row("estimators", KeyType::kList)
          .Meaning("TOF estimators run on the same records, side by side (names must be unique)."));
  add(Row("estimators[].name", KeyType::kString).Required().Meaning("Name in the output."));
  add(Row("estimators[].type", KeyType::kEnum)
          .Choices({"threshold", "xcorr", "phase_mvs", "fmcw", "template_xcorr"}).Required()
          .Meaning("threshold: first crossing (Pullano); xcorr: matched filter (all papers); phase_mvs: per-hop "
                   "phase + minimum-variance search (Saad); fmcw: beat frequency (Laureti; with "
                   "reference_shift_s the modified scheme); template_xcorr: Pullano's template correlation."));
  add(Row("estimators[].blanking_s", KeyType::kNumber).Unit("s").Range(NonNegative()).Default("0")
          .Meaning("Smallest TOF searched, relative to each transmitter's start_s (skips pulse-echo crosstalk)."));
  add(Row("estimators[].max_tof_s", KeyType::kNumber).Unit("s").Range(Positive())
          .DefaultText("none: as far as the record")
          .Meaning("Largest TOF searched, relative to each transmitter's start_s (e.g. keeps a TDM slot's "
                   "estimate out of the next slot)."));
  add(Row("estimators[].level", KeyType::kNumber).Range(Positive()).Default("5").When({"threshold"})
          .Meaning("Threshold: a multiple of the noise floor, or a fraction (0, 1] of the maximum."));
  add(Row("estimators[].noise_window_s", KeyType::kNumber).Unit("s").Range(Positive()).Default("0.001")
          .When({"threshold"})
          .Meaning("Leading part of the record that holds noise only, where the noise floor is measured "
                   "(level_mode: noise_floor); keep it before any feedthrough pulse or arrival."));
  add(Row("estimators[].level_mode", KeyType::kEnum).Choices({"noise_floor", "peak_fraction"})
          .Default("noise_floor").When({"threshold"}).Meaning("What level is relative to."));
  add(Row("estimators[].detector", KeyType::kEnum).Choices({"rectified", "envelope"}).Default("envelope")
          .When({"threshold"}).Meaning("Signal the threshold is applied to."));
  add(Row("estimators[].refine", KeyType::kEnum).Choices({"none", "parabolic"}).Default("parabolic")
          .When({"xcorr", "fmcw", "template_xcorr"})
          .Meaning("Sub-sample refinement of the peak: three-point parabolic fit, or none. (phase_mvs refines "
                   "by the hop phases; its coarse correlation stage is Saad's, without refinement.)"));
  add(Row("estimators[].earliest_peak", KeyType::kNumber).Range(OpenFraction()).When({"xcorr", "phase_mvs"})
          .DefaultText("none: the highest peak")
          .Meaning("Search back from the highest peak for the earliest peak above this fraction of it (Saad "
                   "III-B2, Khyam 5)."));
  add(Row("estimators[].band_loss", KeyType::kNumber).Range(Closed(0, 0.1)).Default("0.001").When({"xcorr", "phase_mvs"})
          .Meaning("The correlator works on the band holding all but this share of the reference's energy "
                   "(positioning/tof_xcorr.h step 2): its response to an arrival of the reference itself moves "
                   "by at most this share of its peak at any lag (phase_mvs: of its coarse correlation stage). 0: every bin but exactly "
                   "zero ones, the full-rate matched filter (slow at high sample rates)."));
  add(Row("estimators[].reference", KeyType::kEnum).Choices({"emission", "filtered"}).Default("emission")
          .When(kCorr).Meaning("Correlate with the emission, or with its transducer-filtered version."));
  add(Row("estimators[].envelope", KeyType::kBool).Default("false").When({"xcorr"})
          .Meaning("Pick the peak of the correlation envelope instead of the carrier peak."));
  add(Row("estimators[].window_samples", KeyType::kInteger).Range(AtLeast(0)).Default("400").When({"phase_mvs"})
          .Meaning("Width of the minimum-variance search window around the correlation estimate (Saad: 401 "
                   "candidates); 0: the per-hop phase refinement alone, without the search."));
  add(Row("estimators[].lowpass_factor", KeyType::kNumber).Range(Positive()).Default("1.15").When({"fmcw"})
          .Meaning("Cut-off of the zero-phase low-pass after mixing, in units of the sweep bandwidth B "
                   "(Laureti: 1.15)."));
  add(Row("estimators[].zero_pad", KeyType::kInteger).Range(AtLeast(1)).Default("1").When({"fmcw"})
          .Meaning("Zero-padding factor of the beat DFT."));
  add(Row("estimators[].reference_shift_s", KeyType::kNumber).Unit("s").Range(NonNegative()).Default("0")
          .When({"fmcw"})
          .Meaning("t0 of Laureti's modified FMCW (eq. 15): mix with s(t + t0); 0 is the standard scheme."));
  add(Row("estimators[].template_distance_m", KeyType::kNumber).Unit("m").Range(Positive()).Required()
          .When({"template_xcorr"}).Meaning("Calibrated distance at which the template record is captured."));

  // Positioning.
  add(Row("positioning", KeyType::kMap).Meaning("From ranges to positions (Ceres)."));
  add(Row("positioning.architecture", KeyType::kEnum).Choices({"passive", "active", "range_only"})
          .Default("range_only")
          .Meaning("passive: receivers locate themselves from fixed transmitters (Khyam); active: fixed "
                   "receivers locate a transmitter (Saad); range_only: distances only, no position."));
  add(Row("positioning.method", KeyType::kEnum).Choices({"toa", "tdoa"}).Default("toa")
          .Meaning("toa: ranges with a known emission time; tdoa: the emission time is unknown."));
  add(Row("positioning.loss", KeyType::kEnum).Choices({"none", "huber", "cauchy"}).Default("none")
          .Meaning("Robust loss of the least-squares solve."));
  add(Row("positioning.loss_scale_m", KeyType::kNumber).Unit("m").Range(Positive()).Default("0.01")
          .Meaning("Scale of the robust loss."));
  add(Row("positioning.mirror", KeyType::kEnum).Choices({"inside", "above", "below"}).Default("inside")
          .Meaning("Coplanar anchors give two mirror solutions: keep the one inside the room, or the one on "
                   "the side of the anchors' plane whose normal has positive (above) or negative (below) "
                   "z (x, then y, for a vertical plane)."));

  // Monte Carlo.
  add(Row("trials", KeyType::kInteger).Range(AtLeast(1)).Default("100")
          .Meaning("Monte Carlo trials per sweep point (and per placement position)."));
  add(Row("seed", KeyType::kInteger).Range(AtLeast(0)).Default("1")
          .Meaning("Seed of every random stream (keyed by seed, point, target, trial, purpose)."));
  add(Row("sweep", KeyType::kMap).NotSweepable()
          .Meaning("Sweep points: `grid:` (cartesian product, first key outermost) or `zip:` (element-wise), "
                   "each a map from a key path to a list of values, or to {start, stop, count}. See "
                   "engine/sweep.h."));
  add(Row("sweep.grid", KeyType::kAny).NotSweepable().Meaning("key path -> values; every combination."));
  add(Row("sweep.zip", KeyType::kAny).NotSweepable().Meaning("key path -> values; lists of one length."));

  // Limits.
  add(Row("limits", KeyType::kMap)
          .Meaning("Refuse scenes that would exceed these sizes (raise them here when you mean it)."));
  add(Row("limits.max_images", KeyType::kInteger).Range(AtLeast(1)).Default("5000000")
          .Meaning("Image sources per geometry, all transmitter-receiver pairs together (about 64 bytes each)."));
  add(Row("limits.max_record_samples", KeyType::kInteger).Range(AtLeast(1)).Default("50000000")
          .Meaning("Samples per receiver record (duration_s x sample_rate_hz)."));
  add(Row("limits.max_memory_mb", KeyType::kNumber).Unit("MB").Range(Positive()).Default("2048")
          .Meaning("Estimated memory of one geometry's images and records (see the rules); `upsim run` also "
                   "refuses a run whose results (the largest point's arrays plus twice the record) exceed it."));
  return t;
}

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else out += c;
  }
  return out;
}

std::string FormatNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

std::string KeyTypeName(KeyType type) {
  switch (type) {
    case KeyType::kNumber: return "number";
    case KeyType::kInteger: return "integer";
    case KeyType::kBool: return "bool";
    case KeyType::kString: return "string";
    case KeyType::kEnum: return "enum";
    case KeyType::kVec3: return "[x, y, z]";
    case KeyType::kVec3List: return "list of [x, y, z]";
    case KeyType::kNumberList: return "list of numbers";
    case KeyType::kIntegerList: return "list of integers";
    case KeyType::kNumberOrSix: return "number or 6 numbers";
    case KeyType::kMap: return "block";
    case KeyType::kNamedMap: return "named blocks";
    case KeyType::kList: return "list of blocks";
    case KeyType::kAny: return "map";
  }
  return "?";
}

bool KeyRange::Contains(double v) const {
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string KeyRange::Text() const {
  if (!bounded()) return "";
  std::string s = (min_open || std::isinf(min)) ? "(" : "[";
  s += FormatNumber(min) + ", " + FormatNumber(max);
  s += (max_open || std::isinf(max)) ? ")" : "]";
  return s;
}

const std::vector<KeySpec>& SceneKeys() {
  static const std::vector<KeySpec> table = BuildTable();
  return table;
}

const KeySpec* FindKey(const std::string& pattern) {
  static const std::map<std::string, const KeySpec*> index = [] {
    std::map<std::string, const KeySpec*> m;
    for (const KeySpec& k : SceneKeys()) m[k.path] = &k;
    return m;
  }();
  auto it = index.find(pattern);
  return it == index.end() ? nullptr : it->second;
}

namespace {
// The parent pattern and the last name of a pattern: "a.b[].c" -> ("a.b[]", "c").
std::pair<std::string, std::string> SplitPattern(const std::string& p) {
  const size_t dot = p.rfind('.');
  if (dot == std::string::npos) return {"", p};
  return {p.substr(0, dot), p.substr(dot + 1)};
}
}  // namespace

std::vector<const KeySpec*> ChildKeys(const std::string& parent_pattern, const std::string& type) {
  std::vector<const KeySpec*> out;
  for (const KeySpec& k : SceneKeys()) {
    if (SplitPattern(k.path).first != parent_pattern) continue;
    if (!type.empty() && !k.when.empty() && std::find(k.when.begin(), k.when.end(), type) == k.when.end()) continue;
    out.push_back(&k);
  }
  return out;
}

std::string PatternOfPath(const std::string& key_path, int* bad_segment) {
  std::string pattern;
  int segment = 0;
  size_t pos = 0;
  auto fail = [&]() {
    if (bad_segment) *bad_segment = segment;
    return std::string();
  };
  if (key_path.empty()) return fail();
  while (pos <= key_path.size()) {
    size_t dot = key_path.find('.', pos);
    if (dot == std::string::npos) dot = key_path.size();
    std::string seg = key_path.substr(pos, dot - pos);
    std::string name = seg;
    bool indexed = false;
    const size_t br = seg.find('[');
    if (br != std::string::npos) {
      name = seg.substr(0, br);
      const std::string rest = seg.substr(br);
      if (rest.size() < 3 || rest.back() != ']' ||
          rest.find_first_not_of("0123456789", 1) != rest.size() - 1)
        return fail();
      indexed = true;
    }
    if (name.empty()) return fail();
    const KeySpec* parent = pattern.empty() ? nullptr : FindKey(pattern);
    std::string next;
    if (parent && parent->type == KeyType::kNamedMap) {
      next = pattern + ".*";
    } else {
      next = pattern.empty() ? name : pattern + "." + name;
    }
    const KeySpec* spec = FindKey(next);
    if (!spec) return fail();
    if (indexed) {
      if (spec->type != KeyType::kList) return fail();
      next += "[]";
    }
    pattern = next;
    ++segment;
    pos = dot + 1;
    if (dot == key_path.size()) break;
  }
  return pattern;
}

int EditDistance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string ClosestWord(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  int best_d = std::numeric_limits<int>::max();
  for (const std::string& c : candidates) {
    int d = EditDistance(word, c);
    // A candidate that starts with what was typed is what was meant ("snr" -> "snr_db", not "std").
    if (word.size() >= 2 && c.size() > word.size() && c.compare(0, word.size(), word) == 0) d = std::min(d, 1);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  const int allowed = std::max(2, static_cast<int>(word.size()) / 2);
  return best_d <= allowed ? best : std::string();
}

const std::vector<std::string>& SceneRules() {
  static const std::vector<std::string> rules = {
      "Every key is checked against this table: unknown keys (the closest valid key is suggested), "
      "keys that belong to another `type`, duplicate keys, missing required keys, wrong types, NaN or "
      "infinity (`.nan`, `.inf`), values outside their range, enum values outside their choices.",
      "`transmitters` and `receivers` hold at least one entry each; ids are unique among transmitters, "
      "receivers and reflectors; estimator names are unique; waveform names use letters, digits, `_` and "
      "`-` only.",
      "Each transmitter and receiver gives exactly one of `position_m` and `placement`. Every position "
      "(fixed, listed, the corners of a grid or random box, reflectors) lies inside the room and at least "
      "1 mm from every wall (kMinWallDistanceM): a point on a wall coincides with its own image, so mount "
      "it 1 mm or more inside. Box corners: min_m <= max_m on every axis; grid counts are three numbers.",
      "A transmitter and a receiver at fixed positions are at least 1 mm apart (kMinTransducerSeparationM).",
      "`facing` and `normal` are not zero vectors.",
      "A transducer name is `ideal` or a file data/transducers/<name>.txt (the data folder is a parameter "
      "of the loader). A file states `center_frequency_hz` and `bandwidth_hz` (-3 dB; resonant parts) or "
      "`high_hz` (wideband parts) on lines `key value`; its centre frequency (the "
      "resonance its band model must represent) enters the sample-rate rule, its band edges do not (a "
      "linear band model adds no frequency to the emission).",
      "Without `access:` every transmitter names a waveform that exists under `waveforms:`; with `access:` "
      "no transmitter gives `waveform` or `start_s` (the scheme assigns them) and `access.waveform` exists. "
      "orthogonal_chirp and fdm need a `chirp` base (fdm also accepts `fmcw`), fhss an `fhss` base without a "
      "`pattern`; tdm needs slot_s at least as long as the base emission.",
      "Waveforms: orthogonal_chirp member < n_members; an fhss pattern has n_hops entries, each naming an "
      "existing slot (0 .. n_slots - 1); an fhss user is below n_slots, and fhss access has at most n_slots "
      "transmitters (only n_slots users can hop without sharing a slot); a samples file exists beside the "
      "scene or under the data folder.",
      "sample_rate_hz is at least twice the highest frequency any model of the scene needs: the top of "
      "every waveform (chirp, fmcw: max(f_start_hz, f_stop_hz); orthogonal_chirp: that + (M - 1) / (M "
      "duration_s); tone_burst: frequency_hz; fhss: f_low_hz + n_slots slot_spacing_hz; samples: "
      "max_frequency_hz when given) and the stated centre frequency of every used transducer.",
      "`noise:` gives at most one of snr_db and std. `multipath:` fits count echoes min_separation_s apart "
      "within max_excess_delay_s.",
      "Estimators fit the emissions: phase_mvs needs every transmitter to hop (fhss); fmcw needs periodic "
      "emissions (fmcw) and reference_shift_s below one period; window_samples and blanking_s fit within "
      "the record.",
      "Positioning: passive needs at least 3 transmitters (4 with tdoa), active at least 3 receivers (4 with "
      "tdoa).",
      "Default duration_s: the latest emission end (start_s + emission length) + the larger of (the room "
      "diagonal / c, twice that with reflectors, + multipath.max_excess_delay_s) and the largest feedthrough "
      "delay_s, + 5 noise.jitter_s + 1 ms (kDefaultDurationMarginS). The diagonal bounds every direct path "
      "wherever a placement puts the transducers. duration_s is required when a waveform's length is unknown "
      "before reading it (HDF5 samples).",
      "Sizes: image sources per transmitter-receiver pair are estimated as (4 pi / 3) (c duration_s)^3 / V "
      "(arrival-time truncation) or (2N + 1)(2N^2 + 2N + 3) / 3 for max_order N, whichever is smaller (1 "
      "for the direct model); all pairs together must not exceed limits.max_images. A record of "
      "duration_s x sample_rate_hz samples must not exceed limits.max_record_samples. Memory, estimated as "
      "64 bytes per image + 8 bytes x record samples x receivers x (transmitters + 2), must not exceed "
      "limits.max_memory_mb. Each message says which limit, its value and how to raise it.",
      "Sweeps: every key path names a sweepable key of this table (the closest one is suggested) and, for "
      "list elements, an entry that exists; no key twice or inside another swept key; no empty value "
      "list; zip lists of one length; at most 1000000 points. Every point is checked against all the rules "
      "above before a run starts.",
  };
  return rules;
}

std::string SceneReferenceMarkdown() {
  std::ostringstream md;
  md << "# Scene file reference (schema `upsim: 1`)\n\n"
     << "Generated from the key table in `engine/keys.cpp` by `SceneReferenceMarkdown()`; do not edit by "
        "hand (a test fails when this file and the table differ). Regenerate with\n"
     << "`UPSIM_UPDATE_REFERENCE=1 build/bin/engine_tests \"[reference]\"`.\n\n"
     << "A scene is one YAML file. Units are SI and in every key's name. Key paths use dots between keys "
        "and `[i]` for list elements (`transmitters[0].position_m`); `*` stands for a user-chosen name "
        "(`waveforms.*.f_start_hz`). Keys marked with a `type:` apply only to entries of those types. "
        "`upsim validate SCENE` checks a file and prints every error as\n"
     << "`file:line: key.path = value: rule`.\n\n"
     << "Start from `scenes/default.yaml`.\n\n";
  std::string section;
  int top_level_sections = 0;
  for (const KeySpec& k : SceneKeys()) {
    const size_t cut = k.path.find_first_of(".[");
    const std::string top = k.path.substr(0, cut);
    const bool container = (k.path == top);
    const bool top_scalar = container && k.type != KeyType::kMap && k.type != KeyType::kList &&
                            k.type != KeyType::kNamedMap;
    const std::string this_section = top_scalar ? std::string("(top level)") : top;
    if (this_section != section) {
      if (!section.empty()) md << "\n";
      section = this_section;
      if (top_scalar) {
        md << (top_level_sections++ ? "## Top level (continued)\n\n" : "## Top level\n\n");
      } else {
        md << "## `" << top << "`\n\n" << Escape(k.meaning) << "\n\n";
      }
      md << "| key | type | unit | range | default | meaning |\n|---|---|---|---|---|---|\n";
      if (!top_scalar) {
        md << "| `" << k.path << "` | " << KeyTypeName(k.type) << " | | | " << (k.required ? "**required**" : "optional")
           << " | " << "(this block) |\n";
        continue;
      }
    }
    std::string type = KeyTypeName(k.type);
    if (k.type == KeyType::kEnum) {
      type.clear();
      for (size_t i = 0; i < k.choices.size(); ++i) type += (i ? " \\| `" : "`") + k.choices[i] + "`";
    }
    std::string def;
    if (k.required) def = "**required**";
    else if (!k.default_yaml.empty()) def = "`" + k.default_yaml + "`";
    else if (!k.default_text.empty()) def = k.default_text;
    else def = "optional";
    if (!k.required && !k.default_yaml.empty() && !k.default_text.empty()) def += " (" + k.default_text + ")";
    std::string key = "`" + k.path + "`";
    if (!k.when.empty()) {
      key += " (type: ";
      for (size_t i = 0; i < k.when.size(); ++i) key += (i ? ", " : "") + k.when[i];
      key += ")";
    }
    std::string meaning = k.meaning;
    if (!k.sweepable) meaning += " Not sweepable.";
    md << "| " << key << " | " << type << " | " << Escape(k.unit) << " | " << k.range.Text() << " | "
       << Escape(def) << " | " << Escape(meaning) << " |\n";
  }
  md << "\n## Rules across keys\n\n";
  for (const std::string& r : SceneRules()) md << "- " << Escape(r) << "\n";
  return md.str();
}

}  // namespace upsim::engine
