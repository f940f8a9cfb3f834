# The tunable damper at the paper's total Kd = Kd1 + Kd2 = 0.1 (Fig. 11 system): the split
# Kd1 : Kd2 (kd_split = Kd1 / 0.1) and the normal load mu N0 that minimise the higher of the two
# resonance peaks, the tuner kept on omega_b (paper Eq. 4: Md = 0.1 / 0.9 = 0.111); nominal and
# under a +-20 % scatter of the friction coefficient (worst case over the ends of the spread).
study: design_split
model: tunable
method: hbm
description: the best Kd1 share of Kd = 0.1 and normal load of the tunable damper (Fig. 11 system)
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.09
  kd1: 0.01
  md: {tune: omega_b}
  mu_n0: 2.0
  mu_gamma: 0.01
solver: {harmonics: 1}
optimize:
  omega: [0.6, 1.4]
  vary: {mu_n0: [0.1, 5.0], kd_split: [0.02, 0.9]}
  tune: omega_b
  grid: 5
  search: polish
  robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, sampler: corners}
  chart: {mu_n0: [1.0, 2.0, 5.0]}
