# Paper Fig. 16: sensitivity to the tuner's size. The tuner stiffness Kd = Kd1 + Kd2 runs over
# 1 %, 6 %, ... 31 % of K (0.9) with the tuner mass tuned to omega_b (paper Eq. 4), so the tuner
# grows in stiffness and mass together; the split Kd1 : Kd2 = 1 : 9 as in fig11.yaml.
# mu_n0 = 2, mu gamma = 0.01, M = 1, C = 0.01 (caption).
study: fig16
model: tunable
method: ti
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  md: {tune: omega_b}
  mu_n0: 2.0
  mu_gamma: 0.01
  omega: {start: 0.6, stop: 1.4, step: 0.0025}
cases:   # kd1: tuner spring to ground (Kd1 of the paper); kd: joint stiffness (Kd2 of the paper)
  - {name: " 1 %", kd1: 0.0009, kd: 0.0081}
  - {name: " 6 %", kd1: 0.0054, kd: 0.0486}
  - {name: "11 %", kd1: 0.0099, kd: 0.0891}
  - {name: "16 %", kd1: 0.0144, kd: 0.1296}
  - {name: "21 %", kd1: 0.0189, kd: 0.1701}
  - {name: "26 %", kd1: 0.0234, kd: 0.2106}
  - {name: "31 %", kd1: 0.0279, kd: 0.2511}
plot:
  title: "Fig. 16: tuner size (Kd as % of K, tuned to $\\omega_b$), $\\mu N_0$ = 2"
  x: omega
  panels: [amp, amp_tuner]
  curves: case
  logy: true
  overlay:
    - {table: conventional, label: "1 dof: conventional damper", where: {mu_n0: 2.0, c: 0.01}, panels: [amp]}
  units: dimensionless
  label: "$K_{d1} + K_{d2}$ = {} of $K$"
