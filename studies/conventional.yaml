# The blade with the conventional (one-DOF) friction damper of Fig. 1 at the tunable studies'
# loads: Kd = 0.1 (the tunable damper's total Kd1 + Kd2), mu gamma = 0.01: the "1 dof" curves of
# Figs. 12-16, at both damping values their captions use.
study: conventional
model: one_dof
method: ti
params:
  m: 1.0
  c: [0.01, 0.1]
  k: 0.9
  f0: 1.0
  kd: 0.1                 # joint stiffness (Kd of the paper's one-DOF model)
  mu_n0: [1.0, 2.0, 5.0, 10.0]
  mu_gamma: 0.01
  omega: {start: 0.4, stop: 1.6, step: 0.005}
plot:
  title: "The conventional one-DOF damper, $K_d$ = 0.1, $\\mu\\gamma$ = 0.01"
  x: omega
  panels: [amp]
  curves: mu_n0
  where: {c: 0.1}
  units: dimensionless
