# Paper Fig. 4: the one-term harmonic balance of the conventional damper, weak coupling.
# System of Ref. [3]: M = 1, C = 0.01, K = 0.9, Kd = 0.1, f0 = 1; mu gamma = 0.1.
study: fig04
model: one_dof
method: hbm
description: one-term HBM amplitude A and offset B, mu gamma = 0.1 (paper Fig. 4)
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  kd: 0.1                 # joint stiffness (Kd of the paper's one-DOF model)
  mu_n0: [-0.2, 0.1, 0.5, 1.0, 2.0, 5.0]
  mu_gamma: 0.1
  omega: {start: 0.92, stop: 1.04, step: 0.01}   # the paper's grid
solver: {harmonics: 1}
plot:
  title: "Fig. 4: one-term HBM, weak coupling ($\\mu\\gamma$ = 0.1)"
  x: omega
  panels: [amp, offset]
  curves: mu_n0
  units: dimensionless
  fine: branch                 # the continuation curve under the paper's grid points
