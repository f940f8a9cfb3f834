# Nonlinear modes of the Fig. 11 system (the tunable damper tuned to the blade, Md = 0.111,
# Kd1 = 0.01, Kd2 = 0.09 as fig11.yaml): both modes of the stuck absorber (mode 1 at 0.821, mode
# 2 at 1.102, the two peaks of Fig. 11), their natural frequency and damping ratio against
# amplitude, one curve per normal load. Where the joint slips, mode 2 becomes the blade mode
# sqrt(K/M) = 0.949 with the tuner decoupled. Mode 1 is the tuner's mode: as the tuner slips,
# the blade amplitude it carries rises (to about 4.4 at mu_n0 = 1) and then falls again, so mode
# 1 is continued in the tuner's amplitude (response: tuner), which grows along the whole curve;
# mode 2 in the blade's. The table has both amplitudes on every row (amp_blade, amp_tuner).
# At mu_n0 = 0.1 mode 1 meets a 3:1 internal resonance near tuner amplitude 32 (3 x 0.3164 =
# 0.949, the blade's frequency; the blade's third harmonic grows to 4.7): the curve turns back
# there in the tuner's amplitude too, and arc-length continuation follows it through the tongue
# to the amplitudes beyond (their message says so).
study: fig11_modes
model: tunable
method: mode
description: nonlinear modes of the Fig. 11 system, frequency and damping ratio against amplitude
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.09
  kd1: 0.01
  md: 0.111
  mu_n0: [-0.2, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0]
  mu_gamma: 0.01
  amp: {start: 0.1, stop: 100.0, num: 61, log: true}
cases:
  - {name: "mode 1 (tuner amplitude)", mode: 1, response: tuner}
  - {name: "mode 2 (blade amplitude)", mode: 2, response: blade}
solver: {harmonics: 5}
plot:
  title: "Fig. 11 system: nonlinear modes 1 (markers, against the tuner's amplitude) and 2 (dashed, the blade's), 5 harmonics"
  x: amp
  panels: [omega, damping_ratio]
  curves: mu_n0
  split: mode
  logx: true
  labels: {omega: "natural frequency $\\omega$", amp: "amplitude $A$ (first harmonic): the tuner's for mode 1, the blade's for mode 2"}
