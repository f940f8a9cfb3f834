# Nonlinear modes of the Fig. 4 system (the conventional damper, mu gamma = 0.1): the damped
# mode's natural frequency and damping ratio against the blade amplitude, one curve per normal
# load (extended periodic motion concept, DESIGN section 9). From the stuck mode
# sqrt((K + Kd)/M) = 1 at small amplitude, through micro-slip (the damping ratio peaks where the
# joint dissipates most per cycle and per unit of modal energy) to gross slip, where the blade
# mode sqrt(K/M) = 0.949 returns; with mu gamma > 0 the contact separates on one side beyond
# A ~ 100 mu N0. mu N0 = -0.2 is open until A = 20 and closes sliding beyond.
# Each line also carries the forced peak for f0 = 1 synthesised from its curve (peak_amp,
# peak_omega: single-nonlinear-mode method; exact for this one-DOF model at one harmonic).
study: fig04_modes
model: one_dof
method: mode
description: nonlinear modes of the Fig. 4 system, frequency and damping ratio against amplitude
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  kd: 0.1
  mu_n0: [-0.2, 0.1, 0.5, 1.0, 2.0, 5.0]
  mu_gamma: 0.1
  amp: {start: 0.1, stop: 1000.0, num: 81, log: true}   # 81 amplitudes, evenly in log
solver: {harmonics: 5}
plot:
  title: "Fig. 4 system: nonlinear mode ($\\mu\\gamma$ = 0.1, 5 harmonics)"
  x: amp
  panels: [omega, damping_ratio]
  curves: mu_n0
  logx: true
  labels: {omega: "natural frequency $\\omega$", amp: "blade amplitude $A$ (first harmonic)"}
