#include "engine/experiment.h"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "acoustics/render.h"
#include "engine/channel.h"
#include "engine/core/errors.h"
#include "engine/core/rng.h"
#include "engine/core/units.h"
#include "engine/plan.h"
#include "engine/prepare.h"
#include "engine/record.h"
#include "engine/scene.h"
#include "engine/scene_yaml.h"
#include "engine/sweep.h"
#include "positioning/crlb.h"
#include "positioning/multilateration.h"
#include "positioning/tof_band_correlator.h"
#include "positioning/tof_xcorr.h"
#include "positioning/trilateration.h"

namespace upsim::engine {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Positions of every transmitter and receiver in one trial.
struct Geometry {
  std::vector<Vec3> tx, rx;
  bool operator<(const Geometry& o) const {
    auto key = [](const Geometry& g) {
      std::vector<double> k;
      for (const auto* v : {&g.tx, &g.rx})
        for (const Vec3& p : *v) k.insert(k.end(), {p.x(), p.y(), p.z()});
      return k;
    };
    return key(*this) < key(o);
  }
};

// What one geometry gives before any random draw.
struct CleanData {
  std::vector<Signal> records;             // per receiver
  std::vector<std::vector<Signal>> links;  // [rx][tx]
  // The links trimmed to where they are above 1e-12 of their peak: the sources of random echoes
  // (a delayed copy costs in proportion to its length; what is cut changes a record by < 1e-12).
  std::vector<std::vector<Signal>> echo_sources;
  // Band-domain records (only when the point uses them): bins [band_lo, band_hi] of the L-point DFT
  // of each receiver's record, and of each echo source placed in the record at the integer sample
  // echo_first[rx][tx] (echo_residual: the source's start minus that sample, in samples);
  // echo_last: its last sample.
  std::vector<std::vector<Complex>> record_band;               // [rx]
  std::vector<std::vector<std::vector<Complex>>> echo_band;    // [rx][tx]
  std::vector<std::vector<long>> echo_first, echo_last;        // [rx][tx]
  std::vector<std::vector<double>> echo_residual;              // [rx][tx]
  std::vector<double> tof_s, distance_m;   // [rx * X + tx]
  std::vector<double> sigma;               // per receiver
  std::vector<double> two_e_over_n0, crlb_carrier_s, crlb_envelope_s;  // [rx * X + tx]
};

int PlacesOf(const PlacementSpec& p) {
  return (p.type == PlacementType::kList || p.type == PlacementType::kGrid)
             ? std::max<int>(1, static_cast<int>(p.positions_m.size()))
             : 1;
}

Vec3 PlaceAt(const PlacementSpec& p, const Vec3& fixed, int visit, std::int64_t trial, RngStream* rng) {
  switch (p.type) {
    case PlacementType::kFixed: return p.positions_m.empty() ? fixed : p.positions_m[0];
    case PlacementType::kList:
    case PlacementType::kGrid: return p.positions_m.empty() ? fixed : p.positions_m[visit % p.positions_m.size()];
    case PlacementType::kTrajectory: return p.positions_m.empty() ? fixed : p.positions_m[trial % p.positions_m.size()];
    case PlacementType::kRandom: {
      Vec3 v;
      for (int a = 0; a < 3; ++a) v[a] = rng->Uniform(p.min_m[a], p.max_m[a]);
      return v;
    }
  }
  return fixed;
}

class Progress {
 public:
  Progress(bool quiet, std::ostream& err) : quiet_(quiet), tty_(isatty(STDERR_FILENO)), err_(err) {}
  void Update(int point, int points, std::int64_t done, std::int64_t total, double seconds) {
    if (quiet_ || !tty_) return;
    const double rate = seconds > 0 ? done / seconds : 0;
    const double left = rate > 0 ? (total - done) / rate : 0;
    char buf[160];
    std::snprintf(buf, sizeof buf, "\rpoint %d/%d  trial %lld/%lld  %.0f trials/s  %.0f s left   ", point + 1,
                  points, static_cast<long long>(done), static_cast<long long>(total), rate, left);
    err_ << buf << std::flush;
  }
  void PointDone(int point, int points, const std::string& label, std::int64_t trials, double seconds) {
    if (quiet_) return;
    if (tty_) err_ << "\r\033[K";
    char buf[256];
    std::snprintf(buf, sizeof buf, "point %d/%d done: %lld trials in %.2f s (%.0f trials/s)%s%s\n", point + 1,
                  points, static_cast<long long>(trials), seconds, seconds > 0 ? trials / seconds : 0.0,
                  label.empty() ? "" : "  ", label.c_str());
    err_ << buf << std::flush;
  }

 private:
  bool quiet_, tty_;
  std::ostream& err_;
};

// Runs one sweep point and returns its result.
class PointRunner {
 public:
  PointRunner(const PreparedPoint& pp, int index, std::uint64_t seed, std::int64_t trials_per_place, int block)
      : pp_(pp), scene_(pp.scene), plan_(pp.plan), index_(index), seed_(seed), block_(block),
        kernel_(pp.plan.sample_rate_hz, pp.plan.propagation.passband_hz) {
    n_tx_ = static_cast<int>(scene_.transmitters.size());
    n_rx_ = static_cast<int>(scene_.receivers.size());
    places_ = 1;
    for (const auto& t : scene_.transmitters) places_ = std::max(places_, PlacesOf(t.placement));
    for (const auto& r : scene_.receivers) places_ = std::max(places_, PlacesOf(r.placement));
    trials_per_place_ = trials_per_place;
    n_trials_ = places_ * trials_per_place;
    arch_ = scene_.positioning.architecture;
    pulse_echo_ = !scene_.reflectors.empty();
    if (pulse_echo_) {
      filtered_.assign(n_rx_, std::vector<Signal>(n_tx_));
      for (int rx = 0; rx < n_rx_; ++rx)
        for (int tx = 0; tx < n_tx_; ++tx)
          filtered_[rx][tx] = FilterThroughTransducers(plan_.transmitters[tx].emission, plan_.transmitters[tx].transducer,
                                                       plan_.receivers[rx].transducer);
    }
    n_targets_ = arch_ == Architecture::kPassive ? n_rx_ : arch_ == Architecture::kActive ? n_tx_ : 0;
    noise_ = std::make_unique<WhiteNoise>(plan_.record_samples);
  }

  // Band-domain records are allowed unless the caller asks for time-domain ones (call before Setup).
  void set_band_domain_allowed(bool allowed) { band_domain_allowed_ = allowed; }
  // Per estimator (scene order): the largest share of its reference's carrier (f^2-weighted)
  // energy that an xcorr correlator leaves out of its band over the transmitters (0 for other
  // types). The links' crlb_carrier_s is the full band's bound; this correlator's is
  // 1 / sqrt(1 - share) times higher.
  std::vector<double> DroppedCarrierShares() const {
    std::vector<double> shares(estimators_.size(), 0.0);
    for (size_t e = 0; e < estimators_.size(); ++e)
      for (const auto& row : estimators_[e])
        for (const auto& est : row)
          if (const auto* x = dynamic_cast<const positioning::XcorrTofEstimator*>(est.get()))
            shares[e] = std::max(shares[e], x->filter().dropped_carrier_share());
    return shares;
  }

  // Bytes of the point's results in memory (PointResult: truth and every estimator's arrays).
  double ResultBytes() const {
    const double links = static_cast<double>(n_rx_) * n_tx_, n_est = static_cast<double>(estimators_.size());
    const double per_trial = links * (16 + n_est * (12 + (n_targets_ == 0 ? 8 : 0))) +
                             n_targets_ * (24 + n_est * 28);
    return per_trial * static_cast<double>(n_trials_);
  }

  // Records of the last Run() made in the band domain and in the time domain.
  std::int64_t band_domain_records() const { return band_records_; }
  std::int64_t time_domain_records() const { return time_records_; }

  // Geometries of every trial and every estimator (templates included). Throws UpsimError when an
  // estimator refuses its set-up: RunExperiment calls it for every point before any work.
  void Setup() {
    if (setup_) return;
    // Geometries of every trial.
    geometry_of_trial_.resize(n_trials_);
    std::map<Geometry, int> ids;
    for (std::int64_t n = 0; n < n_trials_; ++n) {
      const Geometry g = GeometryOf(n);
      auto [it, inserted] = ids.emplace(g, static_cast<int>(geometries_.size()));
      if (inserted) geometries_.push_back(g);
      geometry_of_trial_[n] = it->second;
    }
    clean_.assign(geometries_.size(), nullptr);
    figures_.assign(geometries_.size(), LinkFigures{});
    BuildEstimators();
    BuildTemplates();
    ChooseRecordDomain();
    setup_ = true;
  }

  PointResult Run(Progress* progress, int n_points) {
    const auto t0 = std::chrono::steady_clock::now();
    Setup();
    const bool one_geometry = geometries_.size() == 1;
    PointResult r = Allocate(one_geometry);
    std::vector<char> in_band(static_cast<std::size_t>(n_trials_) * n_rx_, 0);  // per record: band domain?

    for (std::int64_t begin = 0; begin < n_trials_; begin += block_) {
      const std::int64_t end = std::min<std::int64_t>(n_trials_, begin + block_);
      // Noise-free data of the geometries this block needs (kept while later blocks need them).
      std::vector<int> needed;
      for (std::int64_t n = begin; n < end; ++n) needed.push_back(geometry_of_trial_[n]);
      std::sort(needed.begin(), needed.end());
      needed.erase(std::unique(needed.begin(), needed.end()), needed.end());
      for (size_t g = 0; g < clean_.size(); ++g)
        if (clean_[g] && !std::binary_search(needed.begin(), needed.end(), static_cast<int>(g)) &&
            static_cast<int>(g) != 0)
          clean_[g].reset();
      std::vector<int> missing;
      for (int g : needed)
        if (!clean_[g]) missing.push_back(g);
#pragma omp parallel for schedule(dynamic, 1)
      for (int i = 0; i < static_cast<int>(missing.size()); ++i) {
        clean_[missing[i]] = std::make_shared<CleanData>(Render(geometries_[missing[i]]));
        const CleanData& c = *clean_[missing[i]];
        figures_[missing[i]] = LinkFigures{c.sigma, c.two_e_over_n0, c.crlb_carrier_s, c.crlb_envelope_s, true};
      }
#pragma omp parallel for schedule(dynamic, 4)
      for (std::int64_t n = begin; n < end; ++n) RunTrial(n, &r, &in_band);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (progress) progress->Update(index_, n_points, end, n_trials_, s);
    }
    FillLinks(one_geometry, &r);
    band_records_ = std::count(in_band.begin(), in_band.end(), 1);
    time_records_ = static_cast<std::int64_t>(in_band.size()) - band_records_;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (progress) progress->PointDone(index_, n_points, pp_.sweep.Label(), n_trials_, s);
    return r;
  }

 private:
  Geometry GeometryOf(std::int64_t n) const {
    Geometry g;
    const int visit = static_cast<int>(n / trials_per_place_);
    for (int i = 0; i < n_tx_; ++i) {
      RngStream rng(RngKey{seed_, static_cast<std::uint64_t>(index_), static_cast<std::uint64_t>(i),
                           static_cast<std::uint64_t>(n), RngPurpose::kPlacement, 0});
      g.tx.push_back(PlaceAt(scene_.transmitters[i].placement, scene_.transmitters[i].position_m, visit, n, &rng));
    }
    for (int i = 0; i < n_rx_; ++i) {
      RngStream rng(RngKey{seed_, static_cast<std::uint64_t>(index_), static_cast<std::uint64_t>(n_tx_ + i),
                           static_cast<std::uint64_t>(n), RngPurpose::kPlacement, 0});
      g.rx.push_back(PlaceAt(scene_.receivers[i].placement, scene_.receivers[i].position_m, visit, n, &rng));
    }
    return g;
  }

  CleanData Render(const Geometry& g) const {
    std::vector<acoustics::Emitter> emitters(n_tx_);
    for (int i = 0; i < n_tx_; ++i) {
      emitters[i].position_m = g.tx[i];
      emitters[i].facing = scene_.transmitters[i].facing.value_or(Vec3::Zero());
      emitters[i].transducer = plan_.transmitters[i].transducer;
      emitters[i].emission = plan_.transmitters[i].emission;
    }
    std::vector<acoustics::Sensor> sensors(n_rx_);
    for (int i = 0; i < n_rx_; ++i) {
      sensors[i].position_m = g.rx[i];
      sensors[i].facing = scene_.receivers[i].facing.value_or(Vec3::Zero());
      sensors[i].transducer = plan_.receivers[i].transducer;
    }
    acoustics::Propagator prop(plan_.propagation, emitters, sensors);
    std::unique_ptr<acoustics::Propagator> direct;  // the direct paths alone, for random echoes
    if (scene_.multipath.enabled && plan_.propagation.model != acoustics::PropagationModel::kDirect) {
      acoustics::PropagationOptions o = plan_.propagation;
      o.model = acoustics::PropagationModel::kDirect;
      direct = std::make_unique<acoustics::Propagator>(o, emitters, sensors);
    }
    CleanData c;
    const int L = n_rx_ * n_tx_;
    c.links.assign(n_rx_, std::vector<Signal>(n_tx_));
    c.tof_s.resize(L);
    c.distance_m.resize(L);
    c.sigma.resize(n_rx_);
    c.two_e_over_n0.resize(L);
    c.crlb_carrier_s.resize(L);
    c.crlb_envelope_s.resize(L);
    for (int rx = 0; rx < n_rx_; ++rx) {
      Signal rec;
      for (int tx = 0; tx < n_tx_; ++tx) {
        c.links[rx][tx] = prop.RenderLink(rx, tx);
        c.tof_s[rx * n_tx_ + tx] = prop.DirectDelay_s(rx, tx);
        c.distance_m[rx * n_tx_ + tx] = prop.DirectDistance_m(rx, tx);
        if (pulse_echo_) AddReflectorEchoes(g, rx, tx, prop, &c);
        if (tx == 0) {
          rec = c.links[rx][tx];
        } else {
          for (size_t i = 0; i < rec.samples.size(); ++i) rec.samples[i] += c.links[rx][tx].samples[i];
        }
      }
      AddFeedthrough(rx, &rec);
      if (scene_.multipath.enabled) {
        // Echoes copy the direct path only (channel.h), not the room's own images.
        c.echo_sources.emplace_back();
        for (int tx = 0; tx < n_tx_; ++tx)
          c.echo_sources.back().push_back(Trim(direct ? direct->RenderLink(rx, tx) : c.links[rx][tx], 1e-12));
      }
      c.sigma[rx] = NoiseSigma(rx, rec, c);
      for (int tx = 0; tx < n_tx_; ++tx) {
        const auto crlb = positioning::TimeDelayCrlb(c.links[rx][tx], c.sigma[rx]);
        c.two_e_over_n0[rx * n_tx_ + tx] = crlb.two_e_over_n0;
        c.crlb_carrier_s[rx * n_tx_ + tx] = crlb.carrier_tof_s;
        c.crlb_envelope_s[rx * n_tx_ + tx] = crlb.envelope_tof_s;
      }
      c.records.push_back(std::move(rec));
    }
    if (band_domain_) RenderBands(&c);
    return c;
  }

  // The band-domain data of a geometry (CleanData): one L-point real FFT per record and per echo
  // source.
  void RenderBands(CleanData* c) const {
    const int L = plan_.record_samples;
    const double fs = plan_.sample_rate_hz;
    FftwVector<double> x(L);
    FftwVector<Complex> X(L / 2 + 1);
    auto band_of = [&](std::vector<Complex>* out) {
      record_fft_->Forward(x.data(), X.data());
      out->assign(X.begin() + band_lo_, X.begin() + band_hi_ + 1);
    };
    c->record_band.resize(n_rx_);
    for (int rx = 0; rx < n_rx_; ++rx) {
      std::copy(c->records[rx].samples.begin(), c->records[rx].samples.end(), x.begin());
      band_of(&c->record_band[rx]);
    }
    if (!scene_.multipath.enabled) return;
    c->echo_band.assign(n_rx_, std::vector<std::vector<Complex>>(n_tx_));
    c->echo_first.assign(n_rx_, std::vector<long>(n_tx_, 0));
    c->echo_last.assign(n_rx_, std::vector<long>(n_tx_, -1));
    c->echo_residual.assign(n_rx_, std::vector<double>(n_tx_, 0.0));
    for (int rx = 0; rx < n_rx_; ++rx)
      for (int tx = 0; tx < n_tx_; ++tx) {
        const Signal& src = c->echo_sources[rx][tx];
        const double at = (src.start_s - c->records[rx].start_s) * fs;
        const long first = std::lround(at);
        const long n = static_cast<long>(src.samples.size());
        c->echo_first[rx][tx] = first;
        c->echo_last[rx][tx] = first + n - 1;
        c->echo_residual[rx][tx] = at - first;
        std::fill(x.begin(), x.end(), 0.0);
        // A source that does not lie inside the record gets no band (its echoes use the time domain).
        if (n == 0 || first < 0 || first + n > L) {
          c->echo_last[rx][tx] = std::numeric_limits<long>::max();
          continue;
        }
        std::copy(src.samples.begin(), src.samples.end(), x.begin() + first);
        band_of(&c->echo_band[rx][tx]);
      }
  }

  static Signal Trim(const Signal& s, double relative) {
    double peak = 0;
    for (double v : s.samples) peak = std::max(peak, std::abs(v));
    const double floor = peak * relative;
    size_t first = 0, last = s.samples.size();
    while (first < last && std::abs(s.samples[first]) <= floor) ++first;
    while (last > first && std::abs(s.samples[last - 1]) <= floor) --last;
    Signal t;
    t.sample_rate_hz = s.sample_rate_hz;
    t.start_s = s.start_s + first / s.sample_rate_hz;
    t.samples.assign(s.samples.begin() + first, s.samples.begin() + last);
    return t;
  }

  // Pulse-echo reflectors. Each reflector adds one echo per link: the emission through both band
  // models, delayed by the reflected path over c, with spreading, the reflection coefficient,
  // both directivities (at the departure and arrival directions of the reflected ray, at the
  // models' directivity frequency) and air absorption at the transmitter's nominal centre frequency
  // (one number per echo: an approximation; the room's own images use the full band).
  //   plane: the mirror image of the transmitter, gain reflection / (4 pi |image - rx|);
  //   point: gain reflection x (1 m / d2) / (4 pi d1), d1 = |q - tx|, d2 = |rx - q|.
  // With reflectors the truth is the echo of the first reflector: tof_s = (d1 + d2) / c and
  // distance_m = (d1 + d2) / 2 (pulse-echo: the estimated distance is c TOF / 2).
  void AddReflectorEchoes(const Geometry& g, int rx, int tx, const acoustics::Propagator& prop, CleanData* c) const {
    const Vec3& t = g.tx[tx];
    const Vec3& r = g.rx[rx];
    const double speed = plan_.speed_of_sound_m_s;
    for (size_t k = 0; k < scene_.reflectors.size(); ++k) {
      const ReflectorSpec& ref = scene_.reflectors[k];
      Vec3 hit;  // where the reflected ray turns
      double path = 0, gain = 0;
      if (ref.type == ReflectorType::kPlane) {
        const Vec3 n = ref.normal.normalized();
        const Vec3 image = t - 2.0 * (t - ref.position_m).dot(n) * n;
        path = (r - image).norm();
        const double denom = (r - image).dot(n);
        const double u = std::abs(denom) > 0 ? (ref.position_m - image).dot(n) / denom : 0.5;
        hit = image + u * (r - image);
        gain = ref.reflection / (4 * kPi * path);
      } else {
        hit = ref.position_m;
        const double d1 = (hit - t).norm(), d2 = (r - hit).norm();
        path = d1 + d2;
        gain = ref.reflection / (4 * kPi * d1 * d2);
      }
      const auto directivity = [](const acoustics::TransducerModel& m, const std::optional<Vec3>& facing,
                                  const Vec3& dir) {
        if (!facing || facing->norm() == 0 || dir.norm() == 0) return 1.0;
        const double cosang = std::clamp(dir.dot(*facing) / (dir.norm() * facing->norm()), -1.0, 1.0);
        return m.DirectivityGain(std::acos(cosang), m.DirectivityFrequencyHz());
      };
      gain *= directivity(plan_.transmitters[tx].transducer, scene_.transmitters[tx].facing, hit - t);
      gain *= directivity(plan_.receivers[rx].transducer, scene_.receivers[rx].facing, hit - r);
      gain *= prop.medium().AbsorptionFactor(plan_.transmitters[tx].nominal_center_hz, path);
      gain *= prop.LinkScale(rx, tx);
      acoustics::AddDelayedCopy(kernel_, filtered_[rx][tx], path / speed, gain, &c->links[rx][tx]);
      if (k == 0) {
        c->tof_s[rx * n_tx_ + tx] = path / speed;
        c->distance_m[rx * n_tx_ + tx] = path / 2;
      }
    }
  }

  // Pullano's electrical "pulse": the drive coupled into the receiver, gain x emission delayed by
  // the transmitter's start plus delay_s.
  void AddFeedthrough(int rx, Signal* rec) const {
    const FeedthroughSpec& f = scene_.receivers[rx].feedthrough;
    if (!f.enabled || f.gain == 0) return;
    for (int tx = 0; tx < n_tx_; ++tx) {
      Signal e = plan_.transmitters[tx].emission;
      const double delay = e.start_s + f.delay_s;
      e.start_s = 0;
      acoustics::AddDelayedCopy(kernel_, e, delay, f.gain, rec);
    }
  }

  double NoiseSigma(int rx, const Signal& rec, const CleanData& c) const {
    const NoiseSpec& noise = scene_.noise;
    if (noise.mode == NoiseMode::kStd) return noise.std;
    if (noise.mode != NoiseMode::kSnr) return 0.0;
    if (noise.reference == SnrReference::kRecord) return NoiseSigmaForSnr(rec, noise.snr_db);
    // The samples of every transmitter's own direct arrival (their union): silent gaps between
    // TDM slots do not count as signal.
    const double fs = plan_.sample_rate_hz;
    const int n = static_cast<int>(rec.samples.size());
    std::vector<char> in(n, 0);
    for (int tx = 0; tx < n_tx_; ++tx) {
      const Signal& e = plan_.transmitters[tx].emission;
      const int b = std::clamp(static_cast<int>(std::floor((e.start_s + c.tof_s[rx * n_tx_ + tx]) * fs)), 0, n);
      const int f = std::clamp(static_cast<int>(std::ceil((e.end_s() + c.tof_s[rx * n_tx_ + tx]) * fs)), 0, n);
      std::fill(in.begin() + b, in.begin() + f, 1);
    }
    double energy = 0;
    int count = 0;
    for (int i = 0; i < n; ++i)
      if (in[i]) {
        energy += rec.samples[i] * rec.samples[i];
        ++count;
      }
    return count > 0 ? std::sqrt(energy / count / DbToPower(noise.snr_db)) : 0.0;
  }

  PointResult Allocate(bool one_geometry) {
    PointResult r;
    r.index = index_;
    for (const auto& [key, node] : pp_.sweep.overrides) r.swept.emplace_back(key, internal::FlowText(node));
    r.speed_of_sound_m_s = plan_.speed_of_sound_m_s;
    r.trials = static_cast<int>(n_trials_);
    r.receivers = n_rx_;
    r.transmitters = n_tx_;
    r.targets = n_targets_;
    const std::size_t links = static_cast<std::size_t>(n_trials_) * n_rx_ * n_tx_;
    r.truth_tof_s.assign(links, kNaN);
    r.truth_distance_m.assign(links, kNaN);
    if (n_targets_ > 0) r.truth_position_m.assign(static_cast<std::size_t>(n_trials_) * n_targets_ * 3, kNaN);
    for (const auto& ep : plan_.estimators) {
      EstimatorResult e;
      e.name = ep.name;
      e.tof_s.assign(links, kNaN);
      e.status.assign(links, static_cast<std::int32_t>(positioning::TofStatus::kInvalidInput));
      if (n_targets_ > 0) {
        e.position_m.assign(static_cast<std::size_t>(n_trials_) * n_targets_ * 3, kNaN);
        e.position_status.assign(static_cast<std::size_t>(n_trials_) * n_targets_, 0);
        e.position_status_codes =
            "0=ok,1=too_few_anchors,2=degenerate_geometry,3=invalid_input,4=no_convergence,5=singular";
      } else {
        e.distance_m.assign(links, kNaN);
      }
      r.estimators.push_back(std::move(e));
    }
    (void)one_geometry;
    return r;
  }

  void BuildEstimators() {
    estimators_.assign(plan_.estimators.size(), {});
    for (size_t e = 0; e < plan_.estimators.size(); ++e) {
      estimators_[e].assign(n_rx_, std::vector<std::shared_ptr<positioning::TofEstimator>>(n_tx_));
      const EstimatorPlan& ep = plan_.estimators[e];
      if (ep.type == "template_xcorr") continue;  // BuildTemplates
      for (int tx = 0; tx < n_tx_; ++tx) {
        std::string error;
        positioning::TofEstimatorSpec spec = ep.specs[tx];
        // xcorr on the L-point grid, where noise bins are independent: one transform of a record
        // serves every xcorr estimator, and records can be built in the band domain.
        if (spec.type == "xcorr" && !spec.xcorr.allow_partial_overlap && spec.xcorr.fft_size == 0)
          spec.xcorr.fft_size = plan_.record_samples;
        std::shared_ptr<positioning::TofEstimator> est = positioning::MakeTofEstimator(
            spec, ep.references[tx], plan_.record_samples, plan_.sample_rate_hz, &error);
        if (!est) throw UpsimError("estimator " + ep.name + ": " + error);
        for (int rx = 0; rx < n_rx_; ++rx) estimators_[e][rx][tx] = est;
      }
    }
  }

  // template_xcorr: the template of link (rx, tx) is the noise-free record with trial 0's geometry
  // but receiver rx moved along the line from transmitter tx to template_distance_m from it (a
  // calibration at a known distance); its template TOF is the true TOF of that record. The pulse
  // window is the feedthrough's place (never before t = 0); the echo window is automatic.
  void BuildTemplates() {
    for (size_t e = 0; e < plan_.estimators.size(); ++e) {
      const EstimatorPlan& ep = plan_.estimators[e];
      if (ep.type != "template_xcorr") continue;
      for (int rx = 0; rx < n_rx_; ++rx)
        for (int tx = 0; tx < n_tx_; ++tx) {
          Geometry g = geometries_[geometry_of_trial_[0]];
          const Vec3 axis = g.rx[rx] - g.tx[tx];
          if (ep.template_distance_m > 0 && axis.norm() > 0)
            g.rx[rx] = g.tx[tx] + axis.normalized() * ep.template_distance_m;
          const CleanData c = Render(g);
          positioning::TofEstimatorSpec spec = ep.specs[tx];
          spec.template_xcorr.template_record = c.records[rx];
          spec.template_xcorr.template_tof_s = c.tof_s[rx * n_tx_ + tx];
          const Signal& ref = ep.references[tx];
          const double guard = spec.template_xcorr.window_guard * ref.duration_s();
          const double delay = scene_.receivers[rx].feedthrough.enabled ? scene_.receivers[rx].feedthrough.delay_s : 0;
          spec.template_xcorr.pulse_start_s = std::max(0.0, ref.start_s + delay - guard);
          spec.template_xcorr.pulse_end_s = ref.end_s() + delay + guard;
          std::string error;
          std::shared_ptr<positioning::TofEstimator> est =
              positioning::MakeTofEstimator(spec, ref, plan_.record_samples, plan_.sample_rate_hz, &error);
          if (!est) throw UpsimError("estimator " + ep.name + ": " + error);
          estimators_[e][rx][tx] = est;
        }
    }
  }

  // Which estimators take the record's L-point spectrum (xcorr on that grid without min_quality),
  // the union of their bands, and whether records can be built in the band domain: every estimator
  // takes the spectrum and nothing needs the samples (acquisition jitter shifts the whole record,
  // edges included: time domain).
  void ChooseRecordDomain() {
    const int L = plan_.record_samples;
    spectral_.assign(estimators_.size(), std::vector<std::vector<const positioning::XcorrTofEstimator*>>(
                                             n_rx_, std::vector<const positioning::XcorrTofEstimator*>(n_tx_, nullptr)));
    bool all = !estimators_.empty();
    band_lo_ = L / 2;
    band_hi_ = 0;
    for (size_t e = 0; e < estimators_.size(); ++e)
      for (int rx = 0; rx < n_rx_; ++rx)
        for (int tx = 0; tx < n_tx_; ++tx) {
          const auto* x = dynamic_cast<const positioning::XcorrTofEstimator*>(estimators_[e][rx][tx].get());
          if (x && x->fft_size() == L && !x->NeedsSamples()) {
            spectral_[e][rx][tx] = x;
            band_lo_ = std::min(band_lo_, x->filter().band_lo());
            band_hi_ = std::max(band_hi_, x->filter().band_hi());
          } else {
            all = false;
          }
        }
    any_spectral_ = band_lo_ <= band_hi_;
    // The phasors are exact delays at every frequency; the time-domain copies are exact only below
    // the rendering kernel's passband (acoustics/render.h): so the band must lie below it.
    const bool below_passband = band_hi_ * plan_.sample_rate_hz / L <= kernel_.passband_hz();
    band_domain_ = band_domain_allowed_ && all && any_spectral_ && below_passband && !(scene_.noise.jitter_s > 0);
    if (any_spectral_ && !record_fft_) record_fft_ = std::make_shared<RealFft>(L);
  }

  // True when every random echo of receiver rx in this trial (delays[tx], seconds) lands inside the
  // record with the rendering kernel's margin, so that the band-domain phasors (a circular shift of
  // the L-point grid) equal the time-domain copies, which drop what falls outside the record.
  bool EchoesFit(const CleanData& c, int rx, const std::vector<std::vector<double>>& delays) const {
    const double fs = plan_.sample_rate_hz;
    const long L = plan_.record_samples, h = kernel_.half_width() + 1;
    for (int tx = 0; tx < n_tx_; ++tx) {
      if (delays[tx].empty()) continue;
      if (c.echo_last[rx][tx] == std::numeric_limits<long>::max()) return false;
      for (double d : delays[tx]) {
        const double shift = d * fs + c.echo_residual[rx][tx];
        if (c.echo_first[rx][tx] + shift - h < 0 || c.echo_last[rx][tx] + shift + h > L - 1) return false;
      }
    }
    return true;
  }

  // Receiver rx's record of one trial on the band [band_lo_, band_hi_] (b[k - band_lo_]): the
  // noise-free record, each echo as its source's band times a delay phasor (exact on the band; the
  // time-domain copy is exact to the rendering kernel's accuracy, acoustics/render.h), and the
  // noise bins of the stream.
  void BuildBandRecord(const CleanData& c, int rx, const std::vector<std::vector<double>>& delays,
                       const RngStream& noise, Complex* b) const {
    const int L = plan_.record_samples, K = band_hi_ - band_lo_ + 1;
    const double fs = plan_.sample_rate_hz, reflection = scene_.multipath.reflection;
    std::copy(c.record_band[rx].begin(), c.record_band[rx].end(), b);
    for (int tx = 0; tx < n_tx_; ++tx) {
      const Complex* src = delays[tx].empty() ? nullptr : c.echo_band[rx][tx].data();
      for (double d : delays[tx]) {
        // reflection x exp(-2 pi i k D / L), D the shift in samples, by recurrence from k = band_lo
        // (re-seeded every 256 bins against rounding drift, as BandMatchedFilter::Analytic).
        const double shift = d * fs + c.echo_residual[rx][tx];
        const double w = -2.0 * kPi * shift / L;
        const Complex step = std::polar(1.0, w);
        for (int k0 = 0; k0 < K; k0 += 256) {
          Complex p = std::polar(reflection, std::fmod(w * (band_lo_ + k0), 2.0 * kPi));
          const int k1 = std::min(K, k0 + 256);
          for (int k = k0; k < k1; ++k) {
            b[k] += positioning::Mul(src[k], p);
            p = positioning::Mul(p, step);
          }
        }
      }
    }
    noise_->AddBins(c.sigma[rx], noise, band_lo_, band_hi_, b);
  }

  // Receiver rx's record of trial un as samples: echoes, jitter, noise.
  Signal BuildTimeRecord(const CleanData& c, int rx, const std::vector<std::vector<double>>& delays,
                         const RngStream& noise, std::uint64_t un) const {
    Signal rec = c.records[rx];
    for (int tx = 0; tx < n_tx_; ++tx)
      for (double d : delays[tx])
        acoustics::AddDelayedCopy(kernel_, c.echo_sources[rx][tx], d, scene_.multipath.reflection, &rec);
    if (scene_.noise.jitter_s > 0) {
      // The acquisition starts j late: every arrival appears j earlier in the record.
      RngStream rng(RngKey{seed_, static_cast<std::uint64_t>(index_), 0, un, RngPurpose::kJitter,
                           static_cast<std::uint64_t>(rx)});
      const double j = rng.Normal(0.0, scene_.noise.jitter_s);
      Signal shifted = rec;
      std::fill(shifted.samples.begin(), shifted.samples.end(), 0.0);
      acoustics::AddDelayedCopy(kernel_, rec, -j, 1.0, &shifted);
      rec = std::move(shifted);
    }
    noise_->AddTo(c.sigma[rx], noise, &rec);
    return rec;
  }

  void RunTrial(std::int64_t n, PointResult* r, std::vector<char>* in_band) const {
    const CleanData& c = *clean_[geometry_of_trial_[n]];
    const Geometry& g = geometries_[geometry_of_trial_[n]];
    const std::uint64_t un = static_cast<std::uint64_t>(n), pt = static_cast<std::uint64_t>(index_);
    const std::size_t base = static_cast<std::size_t>(n) * n_rx_ * n_tx_;
    for (int l = 0; l < n_rx_ * n_tx_; ++l) {
      r->truth_tof_s[base + l] = c.tof_s[l];
      r->truth_distance_m[base + l] = c.distance_m[l];
    }
    for (int t = 0; t < n_targets_; ++t) {
      const Vec3& p = arch_ == Architecture::kPassive ? g.rx[t] : g.tx[t];
      for (int a = 0; a < 3; ++a) r->truth_position_m[(static_cast<std::size_t>(n) * n_targets_ + t) * 3 + a] = p[a];
    }
    const int L = plan_.record_samples;
    for (int rx = 0; rx < n_rx_; ++rx) {
      // Random echo delays of every link of this receiver (the same draws in either domain).
      std::vector<std::vector<double>> delays(n_tx_);
      if (scene_.multipath.enabled) {
        RandomEchoOptions eo;
        eo.count = scene_.multipath.count;
        eo.reflection = scene_.multipath.reflection;
        eo.min_separation_s = scene_.multipath.min_separation_s;
        eo.max_excess_delay_s = scene_.multipath.max_excess_delay_s;
        for (int tx = 0; tx < n_tx_; ++tx) {
          RngStream rng(RngKey{seed_, pt, 0, un, RngPurpose::kEchoes, static_cast<std::uint64_t>(rx * n_tx_ + tx)});
          delays[tx] = DrawEchoDelays(eo, &rng);
        }
      }
      const RngStream noise(RngKey{seed_, pt, 0, un, RngPurpose::kNoise, static_cast<std::uint64_t>(rx)});
      const bool band = band_domain_ && EchoesFit(c, rx, delays);
      (*in_band)[static_cast<std::size_t>(n) * n_rx_ + rx] = band ? 1 : 0;
      positioning::PooledBuffer<Complex> spectrum;  // the record's L-point spectrum (bins 0..L/2)
      Signal rec;                                   // its samples (time domain only)
      if (band) {
        spectrum.Resize(L / 2 + 1);
        BuildBandRecord(c, rx, delays, noise, spectrum.data() + band_lo_);
      } else {
        rec = BuildTimeRecord(c, rx, delays, noise, un);
        if (any_spectral_) {
          spectrum.Resize(L / 2 + 1);
          record_fft_->Forward(rec.samples.data(), spectrum.data());
        }
      }
      const double start_s = c.records[rx].start_s;
      for (size_t e = 0; e < estimators_.size(); ++e) {
        EstimatorResult& er = r->estimators[e];
        for (int tx = 0; tx < n_tx_; ++tx) {
          const positioning::XcorrTofEstimator* x = spectral_[e][rx][tx];
          const positioning::TofEstimate est =
              x ? x->EstimateFromSpectrum(spectrum.data(), start_s).estimate : estimators_[e][rx][tx]->Estimate(rec);
          const std::size_t l = base + rx * n_tx_ + tx;
          er.status[l] = static_cast<std::int32_t>(est.status);
          er.tof_s[l] = est.status == positioning::TofStatus::kOk ? est.tof_s : kNaN;
          if (n_targets_ == 0) er.distance_m[l] = er.tof_s[l] * plan_.speed_of_sound_m_s * (pulse_echo_ ? 0.5 : 1.0);
        }
      }
    }
    if (n_targets_ > 0)
      for (size_t e = 0; e < estimators_.size(); ++e) Locate(n, g, &r->estimators[e]);
  }

  void Locate(std::int64_t n, const Geometry& g, EstimatorResult* er) const {
    const std::size_t base = static_cast<std::size_t>(n) * n_rx_ * n_tx_;
    const double c = plan_.speed_of_sound_m_s;
    for (int t = 0; t < n_targets_; ++t) {
      std::vector<Vec3> anchors;
      std::vector<double> ranges, times;
      const int n_anchors = arch_ == Architecture::kPassive ? n_tx_ : n_rx_;
      for (int a = 0; a < n_anchors; ++a) {
        const int rx = arch_ == Architecture::kPassive ? t : a;
        const int tx = arch_ == Architecture::kPassive ? a : t;
        const double tof = er->tof_s[base + rx * n_tx_ + tx];
        if (!std::isfinite(tof)) continue;
        anchors.push_back(arch_ == Architecture::kPassive ? g.tx[a] : g.rx[a]);
        ranges.push_back(c * tof);
        times.push_back(tof);
      }
      Vec3 p = Vec3::Constant(kNaN);
      positioning::SolveStatus status;
      if (scene_.positioning.method == PositioningMethod::kTdoa) {
        positioning::MultilaterationOptions o;
        o.loss = loss_;
        o.loss_scale_m = scene_.positioning.loss_scale_m;
        o.bounds = Box{scene_.room.size_m};
        o.mirror = mirror_;
        o.compute_covariance = false;
        const auto s = positioning::Multilaterate(anchors, times, c, o);
        p = s.position_m;
        status = s.status;
      } else {
        positioning::TrilaterationOptions o;
        o.loss = loss_;
        o.loss_scale_m = scene_.positioning.loss_scale_m;
        o.bounds = Box{scene_.room.size_m};
        o.mirror = mirror_;
        o.compute_covariance = false;
        const auto s = positioning::Trilaterate(anchors, ranges, {}, o);
        p = s.position_m;
        status = s.status;
      }
      const std::size_t k = static_cast<std::size_t>(n) * n_targets_ + t;
      er->position_status[k] = static_cast<std::int32_t>(status);
      for (int a = 0; a < 3; ++a) er->position_m[k * 3 + a] = status == positioning::SolveStatus::kOk ? p[a] : kNaN;
    }
  }

  void FillLinks(bool one_geometry, PointResult* r) const {
    LinkTable& L = r->links;
    L.trials = one_geometry ? 1 : static_cast<int>(n_trials_);
    const int links = n_rx_ * n_tx_;
    for (int n = 0; n < L.trials; ++n) {
      const LinkFigures& f = figures_[geometry_of_trial_[n]];  // kept when the geometry was rendered
      if (!f.set) throw UpsimError("internal: link figures of a geometry that was never rendered");
      for (int l = 0; l < links; ++l) {
        L.sigma.push_back(f.sigma[l / n_tx_]);
        L.two_e_over_n0.push_back(f.two_e_over_n0[l]);
        L.crlb_carrier_s.push_back(f.crlb_carrier_s[l]);
        L.crlb_envelope_s.push_back(f.crlb_envelope_s[l]);
      }
    }
  }

 public:
  positioning::RobustLoss loss_ = positioning::RobustLoss::kNone;
  positioning::MirrorChoice mirror_ = positioning::MirrorChoice::kInsideBounds;

 private:
  const PreparedPoint& pp_;
  const Scene& scene_;
  const PointPlan& plan_;
  int index_;
  std::uint64_t seed_;
  int block_;
  int n_tx_ = 0, n_rx_ = 0, n_targets_ = 0, places_ = 1;
  std::int64_t trials_per_place_ = 1, n_trials_ = 1;
  Architecture arch_ = Architecture::kRangeOnly;
  std::vector<Geometry> geometries_;
  std::vector<int> geometry_of_trial_;
  std::vector<std::shared_ptr<CleanData>> clean_;
  // The per-link figures of every geometry (small), kept after its noise-free records are dropped.
  struct LinkFigures {
    std::vector<double> sigma, two_e_over_n0, crlb_carrier_s, crlb_envelope_s;
    bool set = false;
  };
  std::vector<LinkFigures> figures_;
  bool setup_ = false;
  acoustics::FractionalDelayKernel kernel_;  // made once: every delayed copy of the point uses it
  bool pulse_echo_ = false;                  // reflectors present: truth is the first echo
  std::vector<std::vector<Signal>> filtered_;  // [rx][tx] emission through both band models
  std::vector<std::vector<std::vector<std::shared_ptr<positioning::TofEstimator>>>> estimators_;  // [e][rx][tx]
  // The estimators of estimators_ that take the record's spectrum (else nullptr), [e][rx][tx].
  std::vector<std::vector<std::vector<const positioning::XcorrTofEstimator*>>> spectral_;
  std::unique_ptr<WhiteNoise> noise_;
  std::shared_ptr<RealFft> record_fft_;  // L points: the records' spectra
  bool band_domain_allowed_ = true, band_domain_ = false, any_spectral_ = false;
  int band_lo_ = 0, band_hi_ = -1;        // the union of the spectral estimators' bands
  std::int64_t band_records_ = 0, time_records_ = 0;
};

}  // namespace

int RunExperiment(const RunOptions& options, std::ostream& out, std::ostream& err) {
  try {
    // 1. Every point read, parsed and planned before any work.
    Diagnostics diags;
    PreparedScene prepared;
    if (!PrepareScene(options.scene_path, options.data_dir, &prepared, &diags)) {
      err << diags.Format();
      return 2;
    }
    const SceneDocument& doc = prepared.document;
    std::vector<PreparedPoint>& points = prepared.points;
    const Scene& first = points[0].scene;
    const std::uint64_t seed = options.seed.value_or(first.seed);
    for (size_t k = 0; k < points.size(); ++k)
      if (points[k].scene.estimators.empty()) {
        err << options.scene_path << ": no estimators: upsim run has nothing to estimate (add `estimators:`)\n";
        return 2;
      }

    // Every estimator of every point is built once before any work, so that a set-up an estimator
    // refuses (e.g. a template window outside its record) is a refusal (exit 2), not a failure
    // half-way through the run.
    std::map<std::string, double> carrier_share;  // per estimator name, the largest over points
    double results_bytes = 0, largest_point_bytes = 0;  // memory of the results (see below)
    for (size_t k = 0; k < points.size(); ++k) {
      try {
        const std::int64_t trials = options.trials ? *options.trials : points[k].scene.trials;
        PointRunner check(points[k], static_cast<int>(k), options.seed.value_or(points[0].scene.seed), trials, 1);
        check.set_band_domain_allowed(options.band_domain_records);
        check.Setup();
        results_bytes += check.ResultBytes();
        largest_point_bytes = std::max(largest_point_bytes, check.ResultBytes());
        const std::vector<double> shares = check.DroppedCarrierShares();
        for (size_t e = 0; e < shares.size(); ++e) {
          double& s = carrier_share[points[k].plan.estimators[e].name];
          s = std::max(s, shares[e]);
        }
      } catch (const UpsimError& e) {
        err << options.scene_path << ": sweep point " << k << (points[k].sweep.overrides.empty() ? "" : " (" + points[k].sweep.Label() + ")")
            << ": " << e.what() << "\n";
        return 2;
      }
    }

    // The results live in memory: a point's arrays until it is written, and the record, which every
    // commit holds twice (engine/record.h). Refused before any work when that exceeds
    // limits.max_memory_mb (the file's own estimate ignores compression: an upper bound).
    {
      const double mb = (largest_point_bytes + 2 * results_bytes) / 1e6;
      const double limit = first.limits.max_memory_mb;
      if (mb > limit) {
        char line[400];
        std::snprintf(line, sizeof line,
                      "%s: the results need about %.0f MB in memory (the largest point's arrays, %.0f MB, and "
                      "the record held twice while it is committed, %.0f MB) > limits.max_memory_mb = %g: "
                      "raise limits.max_memory_mb, run fewer trials (--trials), or split the sweep\n",
                      options.scene_path.c_str(), mb, largest_point_bytes / 1e6, 2 * results_bytes / 1e6, limit);
        err << line;
        return 2;
      }
    }

    // A correlator that leaves much of the timing information out of its band cannot reach the
    // links' carrier CRLB (the full band's): say so before the run, with the way out.
    if (!options.quiet)
      for (const auto& [name, share] : carrier_share)
        if (share > 0.01) {
          char line[320];
          std::snprintf(line, sizeof line,
                        "note: estimator %s correlates on a band that leaves out %.1f %% of its reference's carrier "
                        "(timing) information: its CRLB is %.1f %% above links/crlb_carrier_s (a smaller "
                        "estimators[].band_loss, or 0 for every bin, keeps more)\n",
                        name.c_str(), 100 * share, 100 * (1 / std::sqrt(1 - std::min(share, 0.999)) - 1));
          err << line;
        }

    // 2. The record.
    RecordHeader header;
    header.seed = seed;
    header.scene_yaml = doc.text;
    header.scene_path = options.scene_path;
    if (options.trials) header.overrides = "--trials " + std::to_string(*options.trials);
    // Time-domain records differ from band-domain ones by rounding (1e-12 s): a resume must not mix them.
    if (!options.band_domain_records) header.overrides += std::string(header.overrides.empty() ? "" : " ") + "--time-domain";
    header.total_points = static_cast<int>(points.size());
    header.error_thresholds_m = DefaultErrorThresholds(points[0].plan.wavelength_m);
    RecordGeometry geo;
    geo.room_size_m = {first.room.size_m.x(), first.room.size_m.y(), first.room.size_m.z()};
    for (const auto& t : first.transmitters)
      geo.transmitter_position_m.insert(geo.transmitter_position_m.end(), {t.position_m.x(), t.position_m.y(), t.position_m.z()});
    for (const auto& r : first.receivers)
      geo.receiver_position_m.insert(geo.receiver_position_m.end(), {r.position_m.x(), r.position_m.y(), r.position_m.z()});
    geo.located = first.positioning.architecture == Architecture::kPassive  ? "receivers"
                  : first.positioning.architecture == Architecture::kActive ? "transmitters"
                                                                            : "none";
    header.geometry = geo;
    std::unique_ptr<RecordWriter> writer;
    // Refusals of the output (an existing file without --force, a resume of another scene, seed or
    // --trials) come before any work: exit 2.
    try {
      if (options.resume) {
        writer = std::make_unique<RecordWriter>(RecordWriter::OpenForResume(options.output_path, header));
      } else {
        RecordWriterOptions wo;
        wo.force = options.force;
        writer = std::make_unique<RecordWriter>(RecordWriter::Create(options.output_path, header, wo));
      }
    } catch (const UpsimError& e) {
      err << "upsim run: " << e.what() << "\n";
      return 2;
    }

    if (options.threads > 0) omp_set_num_threads(options.threads);
    Progress progress(options.quiet, err);
    int committed = 0;
    RunOptions::RecordCounts counts;
    for (size_t k = 0; k < points.size(); ++k) {
      if (writer->IsComplete(static_cast<int>(k))) continue;
      if (options.stop_after_points >= 0 && committed >= options.stop_after_points) break;
      const Scene& s = points[k].scene;
      const std::int64_t trials = options.trials ? *options.trials : s.trials;
      PointRunner runner(points[k], static_cast<int>(k), seed, trials, std::max(1, options.block_trials));
      runner.set_band_domain_allowed(options.band_domain_records);
      runner.loss_ = s.positioning.loss == Loss::kHuber    ? positioning::RobustLoss::kHuber
                     : s.positioning.loss == Loss::kCauchy ? positioning::RobustLoss::kCauchy
                                                           : positioning::RobustLoss::kNone;
      runner.mirror_ = s.positioning.mirror == Mirror::kAbove   ? positioning::MirrorChoice::kPositiveSide
                       : s.positioning.mirror == Mirror::kBelow ? positioning::MirrorChoice::kNegativeSide
                                                                : positioning::MirrorChoice::kInsideBounds;
      const PointResult result = runner.Run(&progress, static_cast<int>(points.size()));
      writer->WritePoint(result);
      counts.band_domain += runner.band_domain_records();
      counts.time_domain += runner.time_domain_records();
      ++committed;
    }
    if (options.record_counts) *options.record_counts = counts;
    if (!options.quiet)
      out << "wrote " << options.output_path << " (" << points.size() << " points; receiver records made in the "
          << "band domain: " << counts.band_domain << ", in the time domain: " << counts.time_domain << ")\n";
    return 0;
  } catch (const std::exception& e) {
    err << "upsim run: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace upsim::engine
