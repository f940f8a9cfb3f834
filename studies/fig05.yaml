# Paper Fig. 5: the one-term harmonic balance of the conventional damper, strong coupling.
# System of Ref. [3]: M = 1, C = 0.01, K = 0.9, Kd = 0.1, f0 = 1; mu gamma = 0.6.
study: fig05
model: one_dof
method: hbm
description: one-term HBM amplitude A and offset B, mu gamma = 0.6 (paper Fig. 5)
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  kd: 0.1                 # joint stiffness (Kd of the paper's one-DOF model)
  mu_n0: [-0.2, 0.1, 0.5, 1.0, 2.0, 5.0]
  mu_gamma: 0.6
  omega: {start: 0.92, stop: 1.04, step: 0.01}   # the paper's grid
solver: {harmonics: 1}
plot:
  title: "Fig. 5: one-term HBM, strong coupling ($\\mu\\gamma$ = 0.6)"
  x: omega
  panels: [amp, offset]
  curves: mu_n0
  units: dimensionless
  fine: branch                 # the continuation curve under the paper's grid points
