# A design space of the tunable damper (notebooks/02-design-space.ipynb): normal load x tuning
# frequency x tuner size, over a band of operating frequencies around the blade's resonance.
# The tuner size is the total Kd = Kd1 + Kd2 (5 % and 11 % of K = 0.9, split 1 : 9 as in
# fig11.yaml); md puts the stuck tuner on omega_d (paper Eq. 4); omega_b = 0.9487.
study: design_space
model: tunable
method: ti
params:
  m: 1.0
  c: 0.01
  k: 0.9
  f0: 1.0
  md: {tune: [0.85, 0.9, 0.95, 1.0, 1.05]}
  mu_n0: [0.5, 1.0, 2.0, 4.0]
  mu_gamma: 0.01
  omega: {start: 0.8, stop: 1.1, step: 0.005}
cases:   # kd1: tuner spring to ground (Kd1 of the paper); kd: joint stiffness (Kd2 of the paper)
  - {name: "Kd 5 % of K", kd1: 0.0045, kd: 0.0405}
  - {name: "Kd 11 % of K", kd1: 0.0099, kd: 0.0891}
plot:
  title: "Design space: peak-hold over tunings ($\\mu N_0$ = 2)"
  x: omega
  panels: [amp]
  curves: md
  where: {mu_n0: 2.0}
  logy: true
