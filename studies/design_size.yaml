# Paper Fig. 16, the tuner's size: Kd = Kd1 + Kd2 from 1 % to 31 % of K (split 1 : 9, the tuner
# tuned to omega_b, so Md = Kd / 0.9 grows with it); per size the normal load mu N0 that
# minimises the higher resonance peak, nominal and under a +-20 % friction scatter (worst case
# over the ends of the spread), and the peak against mu N0 (the paper's mu N0 = 2 among them).
study: design_size
model: tunable
method: hbm
description: the tuner-size trade-off of Fig. 16 (peak against tuner mass), with the best load per size
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  md: {tune: omega_b}
  mu_n0: 2.0
  mu_gamma: 0.01
cases:
  - {name: " 1 %", kd1: 0.0009, kd: 0.0081}
  - {name: " 6 %", kd1: 0.0054, kd: 0.0486}
  - {name: "11 %", kd1: 0.0099, kd: 0.0891}
  - {name: "16 %", kd1: 0.0144, kd: 0.1296}
  - {name: "21 %", kd1: 0.0189, kd: 0.1701}
  - {name: "26 %", kd1: 0.0234, kd: 0.2106}
  - {name: "31 %", kd1: 0.0279, kd: 0.2511}
solver: {harmonics: 1}
optimize:
  omega: [0.6, 1.4]
  vary: {mu_n0: [0.2, 3.0]}
  robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, sampler: corners}
  chart: {mu_n0: [0.5, 1.0, 1.5, 2.0, 3.0]}
