# Paper Fig. 7: one-term HBM (lines) against time integration (lines with symbols), strong coupling (mu gamma = 0.6, text and caption agree).
# The omega grid is four times the paper's 0.01, so that the time-integration peaks are resolved.
study: fig07
model: one_dof
method: [ti, hbm]
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  kd: 0.1                 # joint stiffness (Kd of the paper's one-DOF model)
  mu_n0: [-0.2, 0.1, 0.5, 1.0, 2.0, 5.0]
  mu_gamma: 0.6
  omega: {start: 0.92, stop: 1.04, step: 0.0025}
solver: {harmonics: 1}
plot:
  title: "Fig. 7: HBM (dashed) against time integration, $\\mu\\gamma$ = 0.6"
  x: omega
  panels: [amp]
  curves: mu_n0
  split: method
  units: dimensionless
  difference: [hbm, ti]        # a panel of A_hbm - A_ti per load
