# The blade without any damper (the joint never closes: mu_n0 < 0, mu gamma = 0), at the two
# damping values the paper uses, for the claims about "the system without friction damper" and
# the bare blade's single peak. Time integration and one-term HBM (both exact for a linear blade).
study: bare_blade
model: one_dof
method: [ti, hbm]
params:
  m: 1.0
  c: [0.01, 0.1]
  k: 0.9
  f0: 1.0
  kd: 0.1                 # joint stiffness (Kd of the paper's one-DOF model)
  mu_n0: -1.0
  mu_gamma: 0.0
  omega: {start: 0.4, stop: 1.6, step: 0.0025}
plot:
  title: "The bare blade (no damper), C = 0.01 and 0.1"
  x: omega
  panels: [amp]
  curves: c
  where: {method: ti}
  logy: true
  units: dimensionless
