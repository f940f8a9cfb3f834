# How the split of Kd = Kd1 + Kd2 = 0.1 changes Fig. 11 (mu_n0 = 1 and 2): Kd1 (kd1) is the
# tuner spring to ground, Kd2 (kd) the joint stiffness. A stiffer joint carries more of the
# tuner's inertia force through the friction contact, so it slips at higher loads.
study: fig11_split
model: tunable
method: ti
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  md: 0.111
  mu_n0: [1.0, 2.0]
  mu_gamma: 0.01
  omega: {start: 0.6, stop: 1.4, step: 0.005}
cases:   # kd1: tuner spring to ground (Kd1 of the paper); kd: joint stiffness (Kd2 of the paper)
  - {name: "Kd1 0.01 / Kd2 0.09", kd1: 0.01, kd: 0.09}
  - {name: "Kd1 0.03 / Kd2 0.07", kd1: 0.03, kd: 0.07}
  - {name: "Kd1 0.05 / Kd2 0.05", kd1: 0.05, kd: 0.05}
  - {name: "Kd1 0.07 / Kd2 0.03", kd1: 0.07, kd: 0.03}
plot:
  title: "Fig. 11 with other splits of $K_d$ = 0.1 ($\\mu N_0$ = 2)"
  x: omega
  panels: [amp]
  curves: case
  where: {mu_n0: 2.0}
  units: dimensionless
