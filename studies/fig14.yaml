# Paper Fig. 14: blade (a) and tuner (b) for three tunings, mu_n0 = 5.0, mu gamma = 0.01,
# Md = 0.05 (omega_d > omega_b), 0.111 (omega_d = omega_b), 0.3 (omega_d < omega_b), Kd = 0.1.
# C = 0.1 (caption).
# Split Kd1 = 0.01, Kd2 = 0.09 as in fig11.yaml. The "1 dof" curves: the blade with the
# conventional damper (conventional.yaml) and the bare blade (bare_blade.yaml), labelled.
study: fig14
model: tunable
method: ti
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.09                # joint stiffness (Kd2 of the paper)
  kd1: 0.01               # tuner spring to ground (Kd1 of the paper)
  md: [0.05, 0.111, 0.3]
  mu_n0: 5.0
  mu_gamma: 0.01
  omega: {start: 0.4, stop: 1.6, step: 0.005}
plot:
  title: "Fig. 14: three tunings, $\\mu N_0$ = 5.0, C = 0.1"
  x: omega
  panels: [amp, amp_tuner]
  curves: md
  logy: true
  overlay:
    - {table: conventional, label: "1 dof: conventional damper", where: {mu_n0: 5.0, c: 0.1}, panels: [amp]}
    - {table: bare_blade, label: "1 dof: bare blade", where: {c: 0.1, method: ti}, panels: [amp]}
  units: dimensionless
