# The best normal load of the friction damper at the tip of the 3-DOF cantilever blade of
# studies/blade_tip_damper.yaml (tfd_fast.examples.cantilever_blade: first bending mode at
# omega_1 = 1, 2 % modal damping, tip force cos(omega t), kd = 0.03): the highest resonance
# peak of the tip located (tfd.peak, one-term HBM) and minimised over the tip contact's
# friction limit mu N0 (tip.mu_n0), and the damper performance curve (the peak against
# tip.mu_n0), for the plain tip damper and for the tunable damper at the tip (kd1 = 0.003, the
# tuner on the first mode). A structure's design parameters are <contact>.<kd|mu_n0|mu_gamma>
# and force_scale.
#
#   tfd optimize studies/design_blade_tip.yaml --out results
study: design_blade_tip
model: structure
method: hbm
description: the best tip normal load of the 3-DOF cantilever blade, tip damper and tunable damper (one-term HBM)
structure: {example: cantilever_blade, damping_ratio: 0.02}
params:
  tip.mu_n0: 0.5                      # the base design (the chart and the optimiser vary it)
cases:
  - {name: tip damper, tuner: false}
  - {name: tunable damper, tuner: true, kd1: 0.003}
solver: {harmonics: 1}
optimize:
  omega: [0.7, 1.3]
  vary: {tip.mu_n0: [0.1, 3.0]}
  chart: {tip.mu_n0: {start: 0.1, stop: 3.0, step: 0.1}}
