#!/usr/bin/python3
"""Arithmetic checks on the numbers published in the four seed papers.

Run: /usr/bin/python3 data/papers/verify_arithmetic.py
Reference computation only (numpy); not a build or test dependency. Each block prints the
paper's claim, our recomputation, and a verdict. The README quotes this output.
"""
import numpy as np

rng = np.random.default_rng(20261213)


def hdr(s):
    print("\n== " + s)


# ----------------------------------------------------------------------------- Laureti 2022
hdr("Laureti 2022")
c = 343.0
T, B, fc, fs = 4e-3, 5e3, 40e3, 500e3
f1, f2 = fc - B / 2, fc + B / 2
print(f"f1, f2 = {f1/1e3:.1f}, {f2/1e3:.1f} kHz (Sec. 4: fc 40 kHz, B 5 kHz; Fig. 2 caption 37.5-42.5)")
print(f"1/B = {1/B*1e3:.3f} ms; c/B = {c/B*1e3:.2f} mm (paper: 0.2 ms <-> 68.6 mm, Sec. 3.4);"
      f" with Eq. (1) d = c TOF/2 it would be {c/B/2*1e3:.2f} mm")
print(f"c T/2 = {c*T/2*1e3:.1f} mm (paper: 'T/2 x c ~ 680 mm', Sec. 4); Eq.(1) pulse-echo: {c*T/4*1e3:.1f} mm")
print(f"201 delays on [0, T/2): step {T/2/201*1e6:.3f} us -> {c*T/2/201*1e3:.3f} mm (c dt);"
      f" linspace(0,T/2,201): {T/2/200*1e6:.3f} us -> {c*T/2/200*1e3:.3f} mm; 680/200 = {680/200:.3f} mm;"
      f" in samples at 500 kHz: {T/2/201*fs:.4f} / {T/2/200*fs:.4f}")
for tof, dpaper in [(0.874e-3, 299.78), (1.750e-3, 600.25), (2.624e-3, 900.03)]:
    print(f"  corr example TOF {tof*1e3:.3f} ms: c*TOF = {c*tof*1e3:.2f} mm (paper {dpaper}); c*TOF/2 = {c*tof/2*1e3:.2f}")
for tof, dpaper in [(1.000e-3, 343.27), (1.800e-3, 617.67)]:
    print(f"  FMCW example TOF {tof*1e3:.3f} ms: c*TOF = {c*tof*1e3:.2f} mm (paper {dpaper}); diff {dpaper - c*tof*1e3:+.2f} mm")
kf = B / T
print(f"k_f = B/T = {kf:.4g} Hz/s; beat at dt = T/2: {kf*T/2:.0f} Hz; modified (t0 = 1/B) at dt -> T/2: {kf*(T/2+1/B):.0f} Hz")
print(f"LPF1 fc1 = 1.22 f2 = {1.22*f2/1e3:.3f} kHz; LPF2 fc2 = 1.15 B = {1.15*B/1e3:.3f} kHz")
print(f"modified FMCW: effective delay dt + t0 must stay < T/2 -> dt < {(T/2-1/B)*1e3:.1f} ms"
      f" = {c*(T/2-1/B)*1e3:.1f} mm (c dt); the paper simulates dt up to T/2 ({c*T/2*1e3:.0f} mm)")
for ndft_periods in (1, 2):
    bin_hz = 1 / (ndft_periods * T)
    dtof = bin_hz / kf
    print(f"FMCW DFT over {ndft_periods} period(s): bin {bin_hz:.0f} Hz -> TOF step {dtof*1e3:.2f} ms ->"
          f" {c*dtof*1e3:.1f} mm (c dt); uniform-quantisation std {c*dtof/np.sqrt(12)*1e3:.2f} mm")
print(f"correlation: sample step 1/fs = {1/fs*1e6:.1f} us -> {c/fs*1e3:.3f} mm (c dt);"
      f" quantisation std {c/fs/np.sqrt(12)*1e3:.3f} mm  (Table 2 sigma_Corr at 40 dB: 9.62 mm)")
print(f"T*B = {T*B:.0f} ({10*np.log10(T*B):.1f} dB), Eq. (8)")
print(f"samples: one chirp {T*fs:.0f}, two periods {2*T*fs:.0f}; AD2 buffer 8000 samples = {8000/fs*1e3:.0f} ms at 500 kHz")

# ----------------------------------------------------------------------------- Pullano 2020
hdr("Pullano 2020")
p, phi = 1.5, 7.5
print(f"d_L = p phi / 360 = {p*phi/360:.5f} mm (paper 0.03 mm); steps/turn = {360/phi:.0f}")
print(f"1 turn at pitch 1.5 mm = {p:.2f} mm (paper 1.25 mm for 48 steps); 240 steps = {240*p*phi/360:.2f} mm (paper 6.25)")
print(f"pitch 1.25 mm (M10 fine) gives 1 turn = 1.25 mm, 5 turns = 6.25 mm, d_L = {1.25*7.5/360:.4f} mm")
for n, paper in [(5, 83.3), (10, 106.6), (15, 249.9)]:
    print(f"  {n} cycles at 60 kHz = {n/60e3*1e6:.2f} us (paper {paper} us)")
for tk in (273.15, 293.15, 296.15):
    print(f"  v = 20.555 sqrt(T) at {tk:.2f} K = {20.555*np.sqrt(tk):.2f} m/s; 20.05 sqrt(T) = {20.05*np.sqrt(tk):.2f} m/s")
print(f"Q = 12 at 60 kHz -> f/Q = {60/12:.1f} kHz (paper: bandwidth 5 kHz)")
print(f"105 dB SPL = {20e-6*10**(105/20):.3f} Pa at 0.3 m; -80 dB re 10 V/Pa = {10*10**(-80/20)*1e3:.3f} mV/Pa;"
      f" open-circuit echo at 0.3 m ~ {20e-6*10**(105/20)*10*10**(-80/20)*1e3:.2f} mV")
print(f"range 0.3-0.6 m = 30 cm of travel; Fig. 8 text says 40 cm")
ff = np.linspace(50e3, 70e3, 200001)
Hres = 1 / (1 + 1j * 12 * (ff / 60e3 - 60e3 / ff))
for k in (1, 2):
    m = np.abs(Hres) ** k
    band = ff[m >= m.max() / np.sqrt(2)]
    print(f"{k} second-order resonator(s) Q = 12 at 60 kHz in cascade: -3 dB band {(band[-1]-band[0])/1e3:.2f} kHz")

# ----------------------------------------------------------------------------- Saad 2011
hdr("Saad 2011")
fs_s, c = 117.5e3, 343.0
sp = 460.0
print(f"16 slots x 460 Hz from 28 kHz: top = {28e3+15*sp:.0f} Hz; from 36 kHz down: bottom = {36e3-15*sp:.0f} Hz;"
      f" 16 slots spanning 28-36 exactly: spacing {8e3/15:.1f} Hz; 8 kHz/16 = {8e3/16:.0f} Hz")
print(f"1/T_hop = 1/2.2 ms = {1/2.2e-3:.1f} Hz (tone orthogonality spacing, cf. 460 Hz)")
print(f"hop = 2.2 ms x 117.5 kHz = {2.2e-3*fs_s:.2f} samples; signal 16 x 2.2 = {16*2.2:.1f} ms = {16*2.2e-3*fs_s:.0f} samples")
lam36, lam28 = c / 36e3, c / 28e3
print(f"lambda(36 kHz) = {lam36*1e3:.3f} mm, lambda/2 = {lam36/2*1e3:.3f} mm; lambda(28 kHz) = {lam28*1e3:.3f} mm;"
      f" lambda(40 kHz) = {c/40e3*1e3:.4f} mm (paper Sec. II: 8.575 mm)")
print(f"sample step c/fs = {c/fs_s*1e3:.3f} mm = {lam36/2/(c/fs_s):.3f} samples per lambda/2")
print(f"candidate window 400 samples = {400/fs_s*1e3:.2f} ms = {400*c/fs_s:.3f} m (+-{200*c/fs_s:.3f} m)")
print(f"room 4x4x4 m: longest interior distance {np.sqrt(48):.3f} m (Table VII goes to 7 m)")
# improvement rows
tabs = {
    "I": ([13, 14, 17, 21, 26, 33, 40], [0, 2, 5, 11, 15, 25, 36], [13, 12, 12, 10, 11, 8, 4]),
    "II": ([9, 11, 13, 18, 21, 23, 30], [9, 8, 9, 11, 11, 10, 14], [0, 3, 4, 7, 10, 13, 16]),
    "III": ([4, 7, 10, 18, 18, 28, 55], [0, 1, 2, 2, 4, 21, 41], [4, 6, 8, 16, 14, 7, 14]),
    "IV": ([9, 9, 9, 14, 18, 18, 24], [0, 0, 1, 1, 2, 6, 14], [9, 9, 8, 13, 16, 12, 10]),
}
for k, (wo, w, imp) in tabs.items():
    ok = all(a - b == d for a, b, d in zip(wo, w, imp))
    print(f"Table {k}: 'Improvement' = without - with in every column: {ok}")
print("cross-table: I(0 dB) = 21/11 vs II(refl 0.7) = 21/11; III(0 dB) = 18/2 vs IV(refl 0.7) = 18/2")
snr = [-10, -8, -6, -4, 0, 2, 5, 10]
T5 = {"PM": ([3.84, 2.97, 2.76, 2.43, 1.58, 0.82, 0.17, 0.13], [3.83, 2.96, 2.69, 2.40, 1.56, 0.81, 0.13, 0.03]),
      "CC-INT": ([3.86, 3.43, 3.38, 3.17, 2.84, 2.60, 2.47, 2.25], [3.84, 3.40, 3.23, 3.13, 2.71, 2.35, 1.93, 1.15]),
      "CC": ([3.94, 3.54, 3.23, 3.37, 3.11, 2.87, 2.84, 2.71], [3.91, 3.48, 3.37, 3.30, 2.94, 2.59, 2.24, 1.59])}
for m, (r, s) in T5.items():
    parts = []
    for q, ri, si in zip(snr, r, s):
        parts.append(f"{q}:{np.sqrt(ri**2-si**2):.3f}" if ri >= si else f"{q}:SIGMA>RMSE({si}>{ri})")
    print(f"Table V {m}: implied |bias| = sqrt(RMSE^2 - sigma^2) mm by SNR: " + ", ".join(parts))
for nt, r, s in zip(range(1, 7), [0.11, 0.23, 0.46, 0.73, 1.04, 1.38], [0.01, 0.01, 0.28, 0.59, 0.87, 1.17]):
    print(f"  Table VI NT={nt}: implied |bias| {np.sqrt(r*r-s*s):.3f} mm")
rng_m = [0.5, 1, 2, 4, 5, 6, 7]
r7 = [0.018, 0.021, 0.104, 0.630, 0.876, 1.276, 1.894]
s7 = [0.007, 0.012, 0.058, 0.630, 0.876, 1.274, 1.894]
for R, r, s in zip(rng_m, r7, s7):
    snr_r = 20 - 20 * np.log10(R / 0.5)
    print(f"  Table VII {R} m: SNR if 1/r spreading and 20 dB at 0.5 m = {snr_r:+.1f} dB;"
          f" implied |bias| {np.sqrt(max(r*r-s*s,0)):.3f} mm; RMSE {r}")
print("  (Table V PM RMSE for comparison: 2 dB 0.82, 0 dB 1.58, -4 dB 2.43 mm, at reflection 0.7)")

# ----------------------------------------------------------------------------- Khyam 2017
hdr("Khyam 2017")
sim = {"Proposed": (1.82, 2.67), "TDM": (1.45, 2.13), "FDM": (6.04, 8.87)}
exp = {"Proposed": (4.54, 6.68), "TDM": (4.05, 5.95), "FDM": (12.86, 18.92)}
for name, tab in (("simulation", sim), ("experiment", exp)):
    for k, (r, p90) in tab.items():
        lo, hi = (p90 - 0.005) / (r + 0.005), (p90 + 0.005) / (r - 0.005)
        print(f"  {name} {k}: 90%/RMSE = {p90/r:.4f}; interval allowed by 2-decimal rounding [{lo:.4f}, {hi:.4f}];"
              f" contains 1.468: {lo <= 1.468 <= hi}")
print(f"  simulation intervals intersect in [{max((p-0.005)/(r+0.005) for r,p in sim.values()):.4f},"
      f" {min((p+0.005)/(r-0.005) for r,p in sim.values()):.4f}]")
print(f"  experiment intervals intersect in [{max((p-0.005)/(r+0.005) for r,p in exp.values()):.4f},"
      f" {min((p+0.005)/(r-0.005) for r,p in exp.values()):.4f}]")
print(f"  FDM/TDM RMSE sim {6.04/1.45:.3f}, exp {12.86/4.05:.3f}; Proposed/TDM sim {1.82/1.45:.3f}, exp {4.54/4.05:.3f}")
# Gaussian reference ratios
n = 2_000_000
for k in (1, 2, 3):
    e = np.linalg.norm(rng.standard_normal((n, k)), axis=1)
    print(f"  isotropic Gaussian in {k}D: p90/RMSE = {np.quantile(e, .9)/np.sqrt(np.mean(e**2)):.4f}")
# Table 1 geometry, equal independent range noise -> position covariance sigma^2 (J^T J)^-1
refs = np.array([[-0.60, 0.60, 0.0], [0.60, 0.60, 0.0], [0.0, 1.20, 0.0]])
tgt = np.array([-0.05, 0.95, 1.00])
d = np.linalg.norm(tgt - refs, axis=1)
print(f"  Table 1 ranges: {np.round(d, 4)} m; TOF at 345.1 m/s: {np.round(d/345.1*1e3, 3)} ms")
J = (tgt - refs) / d[:, None]
C = np.linalg.inv(J.T @ J)
ev = np.sqrt(np.linalg.eigvalsh(C))
print(f"  DOP axes (position std per unit range std): {np.round(ev, 3)}; PDOP = {np.sqrt(np.trace(C)):.3f}")
L = np.linalg.cholesky(C)
e = np.linalg.norm(rng.standard_normal((n, 3)) @ L.T, axis=1)
print(f"  Table 1 geometry, Gaussian range noise: p90/RMSE = {np.quantile(e, .9)/np.sqrt(np.mean(e**2)):.4f}")
print(f"  implied per-range std for TDM sim RMSE 1.45 mm: {1.45/np.sqrt(np.trace(C)):.3f} mm")
# Same, through the exact nonlinear trilateration with z > 0
def tri(r):
    # closed form for refs at z = 0
    x1, y1 = refs[0, :2]; x2, y2 = refs[1, :2]; x3, y3 = refs[2, :2]
    A = np.array([[2*(x2-x1), 2*(y2-y1)], [2*(x3-x1), 2*(y3-y1)]])
    b = np.stack([r[:, 0]**2 - r[:, 1]**2 + x2**2 - x1**2 + y2**2 - y1**2,
                  r[:, 0]**2 - r[:, 2]**2 + x3**2 - x1**2 + y3**2 - y1**2], axis=1)
    xy = np.linalg.solve(A, b.T).T
    z2 = r[:, 0]**2 - (xy[:, 0]-x1)**2 - (xy[:, 1]-y1)**2
    return np.column_stack([xy, np.sqrt(np.maximum(z2, 0))])
for sig in (0.5e-3, 2e-3):
    r = d[None, :] + sig * rng.standard_normal((400_000, 3))
    e = np.linalg.norm(tri(r) - tgt, axis=1)
    print(f"  closed-form trilateration, range std {sig*1e3:.1f} mm: RMSE {np.sqrt(np.mean(e**2))*1e3:.3f} mm,"
          f" p90/RMSE = {np.quantile(e,.9)/np.sqrt(np.mean(e**2)):.4f}")
# orthogonal chirp members (Eqs. 6, 8, 9) at 1 MHz, 35-45 kHz / 5 ms, M = 3
fsk, Tc, M = 1e6, 5e-3, 3
N = int(round(Tc * fsk))
t = np.arange(N) / fsk
base = np.exp(2j*np.pi*(35e3*t + 0.5*(10e3/Tc)*t**2))
s1 = np.tile(base, M)
tt = np.arange(M*N) / fsk
members = [np.real(s1 * np.exp(2j*np.pi*i*tt/(M*Tc))) for i in range(M)]
def xc_lin(a, b):
    n2 = 1 << int(np.ceil(np.log2(len(a) + len(b))))
    r = np.fft.irfft(np.fft.rfft(a, n2) * np.conj(np.fft.rfft(b, n2)), n2)
    return np.concatenate([r[-(len(b)-1):], r[:len(a)]])  # lags -(len(b)-1) .. len(a)-1
def xc_circ(a, b):
    return np.fft.irfft(np.fft.rfft(a) * np.conj(np.fft.rfft(b)), len(a))
lags = np.arange(-(M*N-1), M*N)
for i in range(M):
    ac = np.abs(xc_lin(members[i], members[i])); pk = ac.max()
    def near(l):
        w = (lags > l - 50) & (lags < l + 50)
        return ac[w].max() / pk
    print(f"  member {i+1} linear autocorrelation: lag +-Tc {near(N):.3f}/{near(-N):.3f}, +-2Tc {near(2*N):.3f}/{near(-2*N):.3f}"
          f" (peak 1); circular over 15 ms: lag Tc {np.abs(xc_circ(members[i], members[i]))[N]/np.abs(xc_circ(members[i], members[i]))[0]:.3f}")
pk = np.abs(xc_lin(members[0], members[0])).max()
for i, j in ((0, 1), (0, 2), (1, 2)):
    cl = np.abs(xc_lin(members[i], members[j])) / pk
    cc = np.abs(xc_circ(members[i], members[j])) / np.abs(xc_circ(members[0], members[0])).max()
    z = cl[(lags > -50) & (lags < 50)].max()
    s = cl[(lags > N-50) & (lags < N+50)].max()
    print(f"  members {i+1},{j+1}: linear xcorr max {cl.max():.3f} (near lag 0: {z:.3f}, near lag Tc: {s:.3f});"
          f" circular xcorr max {cc.max():.2e}")
print(f"  sub-carrier spacing 1/(M Tc) = {1/(M*Tc):.2f} Hz; f_b*v/f_c = {66.67*345.1/40e3:.3f} m/s (paper 0.58)")
print(f"  Eq. (10): 10 us x 344 m/s = {10e-6*344*1e3:.2f} mm (paper ~3.6 mm); 0.5 mm/344 = {0.5e-3/344*1e6:.3f} us"
      f" -> {344/0.5e-3/1e6:.3f} MHz (paper 0.7)")
print(f"  one sample at 1.33 MHz = {344/1.33e6*1e3:.3f} mm, at 1 MHz = {344/1e6*1e3:.3f} mm (paper: 0.344 mm 'at 1.33 MHz')")
print(f"  v = 331.3 + 0.6*23 = {331.3+0.6*23:.2f} m/s (paper 345.10)")
print(f"  Fig. 9: 1/(Ts B) = {1/(1e-6*10e3):.0f} and {1/(1e-6*6e3):.1f} samples (paper 100, 167)")
print(f"  1/B = {1/10e3*1e3:.2f} ms = {345.1/10e3*1e3:.1f} mm path (min echo separation); Tc = 5 ms = {345.1*5e-3:.3f} m path")
# CRLB-style floor for TDM (one 5 ms chirp, SNR 0 dB per sample, full-band noise at 1 MHz)
E_over = N * 1.0  # 2E/N0 = sum s^2 / sigma^2 = N * SNR
bw = np.fft.rfftfreq(4*N, 1/fsk); S = np.abs(np.fft.rfft(np.real(base), 4*N))**2
fr = np.sqrt(np.sum(bw**2*S)/np.sum(S)); fe = np.sqrt(np.sum((bw-np.sum(bw*S)/np.sum(S))**2*S)/np.sum(S))
for lab, beta in (("carrier", fr), ("envelope", fe)):
    st = 1/(2*np.pi*beta*np.sqrt(E_over))
    print(f"  TDM CRLB at SNR 0 dB per sample (2E/N0 = {E_over:.0f}), {lab} beta {beta:.0f} Hz: sigma_tau {st*1e9:.1f} ns ="
          f" {st*345.1*1e3:.4f} mm -> position RMSE ~ {st*345.1*np.sqrt(np.trace(C))*1e3:.3f} mm (paper 1.45)")

# ----------------------------------------------------------------------------- earliest-peak rule: raw vs envelope
hdr("Earliest-peak (0.7 ratio) on the raw correlation: height of the neighbouring carrier lobes")


def raw_lobes(sig, fs_hz):
    n2 = 1 << int(np.ceil(np.log2(2 * len(sig))))
    r = np.fft.irfft(np.abs(np.fft.rfft(sig, n2)) ** 2, n2)
    r = np.concatenate([r[-len(sig):], r[:len(sig)]]) / r[0]
    mid = len(sig)
    # local maxima of the raw correlation before the main peak, in order of distance
    loc = [k for k in range(mid - 1, 1, -1) if r[k] > r[k - 1] and r[k] >= r[k + 1]]
    return [(mid - k, r[k]) for k in loc[:3]]


t = np.arange(int(5e-3 * 1e6)) / 1e6
chirp = np.cos(2 * np.pi * (35e3 * t + 0.5 * (10e3 / 5e-3) * t ** 2))
print("  Khyam 35-45 kHz / 5 ms chirp at 1 MHz, lobes before the main peak (lag samples, height):",
      [(l, round(h, 3)) for l, h in raw_lobes(chirp, 1e6)])
fs_s = 117.5e3
slots = 36e3 - 460.0 * np.arange(15, -1, -1)   # option (b): 29.1 ... 36.0 kHz
perm = np.random.default_rng(1).permutation(16)
n_tot = int(round(16 * 2.2e-3 * fs_s))
tt = np.arange(n_tot) / fs_s
hop = np.minimum((tt / 2.2e-3).astype(int), 15)
fhss = np.sin(2 * np.pi * np.cumsum(slots[perm][hop]) / fs_s)  # continuous-phase hops
print("  Saad FHSS (16 x 2.2 ms, 29.1-36 kHz, continuous phase) at 117.5 kHz, lobes before the main peak:",
      [(l, round(h, 4)) for l, h in raw_lobes(fhss, fs_s)])
