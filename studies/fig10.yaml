# Paper Fig. 10: blade and tuner displacements converging from rest (time integration).
# The paper does not give this case's load or frequency; these are the Fig. 11 system at
# mu_n0 = 2 just below the tuning frequency. Split Kd1 = 0.01, Kd2 = 0.09: see fig11.yaml.
study: fig10
model: tunable
method: ti
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.09                # joint stiffness (Kd2 of the paper)
  kd1: 0.01               # tuner spring to ground (Kd1 of the paper)
  md: 0.111
  mu_n0: 2.0
  mu_gamma: 0.01
  omega: 0.9
history: {periods: 200, every: 4}
# the history is sampled on the step grid: 256 steps a period, every 4th kept
solver: {steps_per_period: 256}
plot:
  title: "Fig. 10: (a) blade, (b) tuner, from rest ($\\mu N_0$ = 2, $\\omega$ = 0.9)"
  x: t
  panels: [x, y]
  curves: null
  units: dimensionless
  envelope: period             # extremes of each cycle over the 200 cycles
  cycles: [1, 5, 20, 50, 200]  # and these single cycles beside them
