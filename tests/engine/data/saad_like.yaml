# Fixture: Saad-like FHSS, active architecture, random transmitter per trial.
upsim: 1
name: saad_like
sample_rate_hz: 117500
duration_s: 0.06
room: {size_m: [4, 4, 4], reflection: [0.5, 0.5, 0.5, 0.5, 0.2, 0.7]}
propagation: {model: image_source, max_order: 3}
transmitters:
  - {id: T, placement: {type: random, min_m: [0.5, 0.5, 0.5], max_m: [3.5, 3.5, 1.5]}, transducer: ideal}
receivers:
  - {id: R1, position_m: [0.1, 0.1, 3.9], transducer: spm0204}
  - {id: R2, position_m: [3.9, 0.1, 3.9], transducer: spm0204}
  - {id: R3, position_m: [3.9, 3.9, 3.9], transducer: spm0204}
  - {id: R4, position_m: [0.1, 3.9, 3.9], transducer: spm0204}
waveforms:
  hops: {type: fhss, f_low_hz: 28000, slot_spacing_hz: 500, n_slots: 16, n_hops: 16, hop_duration_s: 0.0022}
access: {scheme: fhss, waveform: hops}
noise: {snr_db: 10, reference: emission}
estimators:
  - {name: cc, type: xcorr, refine: none}
  - {name: cc_int, type: xcorr, refine: parabolic, earliest_peak: 0.7}
  - {name: pm, type: phase_mvs, window_samples: 400, earliest_peak: 0.7}
positioning: {architecture: active, method: toa, loss: cauchy, loss_scale_m: 0.01}
limits: {max_memory_mb: 512}
trials: 400
sweep:
  grid:
    noise.snr_db: [0, 10, 20, 30]
    room.reflection: [0.2, 0.5, 0.8]
