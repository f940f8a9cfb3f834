# The best normal load of the conventional damper (paper Figs. 4 and 5, one-term HBM): the
# highest resonance peak located (tfd.peak) and minimised over mu N0 (tfd.optimize), nominal
# and under a +-20 % scatter of the friction coefficient (mu N0 and mu gamma together, the worst
# case over the nominal point and the two ends of the spread); and the performance curve.
study: design_load
model: one_dof
method: hbm
description: the best normal load mu N0 of Figs. 4 (mu gamma 0.1) and 5 (mu gamma 0.6), one-term HBM
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  kd: 0.1
  mu_n0: 1.0
  mu_gamma: [0.1, 0.6]
solver: {harmonics: 1}
optimize:
  omega: [0.85, 1.15]
  vary: {mu_n0: [0.1, 5.0]}
  robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, sampler: corners}
  chart: {mu_n0: {start: 0.1, stop: 5.0, num: 25}}
