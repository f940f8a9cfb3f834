# A 3-DOF lumped cantilever blade with a friction damper at its tip, and the same blade with the
# tunable damper at its tip (the paper's tuner: a mass md on a spring kd1, joined to the tip by
# the Jenkins joint), tuned to the blade's first bending mode.
#
# The blade is tfd_fast.examples.cantilever_blade: three masses (a uniform beam of mass 1 lumped
# onto x/L = 1/3, 2/3, 1) on a massless Euler-Bernoulli cantilever whose stiffness puts the first
# bending mode at omega_1 = 1; 2 % viscous damping in that mode (stiffness-proportional); a force
# cos(omega t) at the tip. Each contact has kd = 0.03 (about 11 % of the first mode's
# tip-normalised stiffness, 0.273, the paper's Kd/K). The tuner's md is left to the generator:
# md = (kd1 + kd) / omega_1^2 puts the stuck tuner on the first bending mode (paper Eq. 4).
#
#   tfd run studies/blade_tip_damper.yaml --out results
#   tfd plot results/blade_tip_damper.parquet
study: blade_tip_damper
model: structure
method: ti
structure: {example: cantilever_blade, damping_ratio: 0.02}
params:
  tip.mu_n0: [0.2, 1.0, 5.0]          # the tip contact's friction limit at rest
  omega: {start: 0.75, stop: 1.25, step: 0.01}
cases:
  - {name: tip damper, tuner: false}
  - {name: tunable damper, tuner: true, kd1: 0.003}
plot:
  title: "3-DOF cantilever blade: tip damper (markers) and tunable damper (dashed)"
  x: omega
  panels: [amp_tip, amp_tuner]
  curves: mu_n0_tip
  split: case
