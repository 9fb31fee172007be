// Experiment: the trial loop of `upsim run`, from a scene file to a complete HDF5 record.
//
// For every sweep point (engine/sweep.h), in order:
//   1. the point's scene is parsed and planned (engine/plan.h) — all points are checked before
//      any work, and a refusal anywhere stops the run with exit status 2;
//   2. each trial's geometry is resolved from the placements: fixed; a list or grid of places
//      (each place visited with every trial: the record holds V x trials trials, visit-major,
//      V the longest list; a shorter list is reused cyclically, visit v at its place v mod length);
//      random uniform in a box, drawn per trial; or a trajectory (trial n at place n mod length);
//   3. noise-free records are rendered once per distinct geometry (acoustics::Propagator) and
//      reused by every trial of that geometry; a receiver's record is the sum of its links (and of
//      its feedthrough pulse and reflector echoes); the
//      per-link 2E/N0 and CRLB are those of the noise-free link as rendered (room images
//      included, so with reflective walls the bound is optimistic for the direct path);
//   4. per trial: random echoes (engine/channel.h), the acquisition jitter and white noise are
//      added to a copy (of samples, or of the band: see below); every estimator runs on every
//      (receiver, transmitter) link; positions are solved per the architecture:
//        passive     each receiver locates itself from the transmitters (anchors),
//        active      each transmitter is located by the receivers (anchors),
//        range_only  no position: distance_m = c TOF per link;
//   5. the point is handed to the RecordWriter, which commits it atomically (engine/record.h).
//
// Band-domain records. The estimators see a record only through bins [k_lo, k_hi] of its L-point
// DFT (xcorr, positioning/tof_xcorr.h: the band where the reference has its energy, a few hundred
// of the L/2 bins at 1 MHz), so when every estimator of a point is xcorr (without min_quality) and
// there is no acquisition jitter, a trial's record is never made as samples: it is built on those
// bins as the noise-free record's band (one FFT per geometry), plus each random echo as its
// source's band times the delay phasor exp(-2 pi i k D / L), plus the noise's own bins
// (engine/channel.h, WhiteNoise: the L-point bins of white noise are independent, and the engine
// draws the same bins in either domain). That is the time-domain record's band exactly, but for
// the rendering kernel's error on the echoes (acoustics/render.h, below 1e-5 of the echo) and
// rounding: tests/engine/experiment_test.cpp runs both domains on one seed and compares the
// estimates. A receiver's record is made in the time domain instead when one of its echoes would
// run past the record's end (the time domain drops that part, a phasor would wrap it to the start),
// and every record of a point is when the band reaches above the rendering passband (there the
// time-domain copies roll off and the phasors do not) or with jitter. The band domain needs the
// correlators on the record's own L-point grid (xcorr's fft_size = L, set by the engine): for a
// record length with large prime factors FFTW is a few times slower than at NextFastFftSize.
// Time-domain records are transformed once, and every xcorr estimator reads that one spectrum.
// Either way the noise is WhiteNoise's (white, Gaussian, sigma as in engine/channel.h).
//
// Before any work `upsim run` notes (stderr, unless quiet) every xcorr estimator whose band leaves
// out more than 1 % of its reference's carrier (f^2-weighted) energy: the links' crlb_carrier_s is
// the full band's bound, and such a correlator's is 1 / sqrt(1 - share) times higher.
//
// Reproducibility: every random draw comes from an RngStream keyed by (seed, point, target,
// trial, purpose, sub), trials write only their own slots of preallocated arrays, and FFT plans
// are deterministic (FFTW_ESTIMATE), so the file's datasets are bit-identical for any thread
// count. The random keys: placement (target = transducer index, transmitters first), echoes
// (sub = receiver * transmitters + transmitter), jitter and noise (sub = receiver).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

namespace upsim::engine {

struct RunOptions {
  std::string scene_path;
  std::string output_path;
  std::string data_dir;              // holds transducers/ (see DefaultDataDir())
  std::optional<int> trials;         // overrides the scene's trials
  std::optional<std::uint64_t> seed; // overrides the scene's seed
  int threads = 0;                   // 0: OpenMP's default
  bool resume = false;
  bool force = false;
  bool quiet = false;
  // Trials processed (and noise-free geometries cached) per block: bounds memory.
  int block_trials = 256;
  // Stop after committing this many points (-1: all). For tests of --resume: it leaves the file
  // exactly as an interrupted run would.
  int stop_after_points = -1;
  // Records built in the band domain where the point allows it (see "Band-domain records" above);
  // false: every record in the time domain (slower; the check that the band domain changes nothing).
  bool band_domain_records = true;
  // When set, receives how many receiver records of the run were made in each domain (also printed
  // on the final line unless quiet).
  struct RecordCounts {
    std::int64_t band_domain = 0, time_domain = 0;
  }* record_counts = nullptr;
};

// Runs the experiment; returns 0, 1 (run-time failure) or 2 (refused input). Never throws.
int RunExperiment(const RunOptions& options, std::ostream& out, std::ostream& err);

}  // namespace upsim::engine
