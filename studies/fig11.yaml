# Paper Fig. 11: the tunable damper tuned to the blade, omega_d = omega_b (Md = 0.111),
# M = 1, C = 0.1, K = 0.9, Kd1 + Kd2 = 0.1, mu gamma = 0.01 (caption).
# mu_n0: the caption lists -0.2, 0.1, 0.5, 1, 2, 5, the text -0.2, 1, 2, 5, 10. The caption is
# followed, and 10 is added so that the text's claim (5 and 10 coincide) can be checked.
# The split of Kd = 0.1: the paper gives only the total. Kd1 = 0.01 (kd1, the tuner spring to
# ground), Kd2 = 0.09 (kd, the joint stiffness) reproduces most of the paper's statements: 5 and
# 10 coincide (always stuck), 1 and 2 lower both peaks below the stuck absorber's and the bare
# blade's; with Kd1 >= 0.05 the joint cannot slip at mu_n0 = 2 and that case coincides with the
# stuck absorber.
# fig11_split.yaml shows how the split changes the figure. omega grid 0.0025 resolves the peaks.
study: fig11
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
  mu_n0: [-0.2, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0]
  mu_gamma: 0.01
  omega: {start: 0.6, stop: 1.4, step: 0.0025}
plot:
  title: "Fig. 11: tuned to $\\omega_b$ ($M_d$ = 0.111, $K_{d1}$ = 0.01, $K_{d2}$ = 0.09)"
  x: omega
  panels: [amp, amp_tuner]
  curves: mu_n0
  units: dimensionless
