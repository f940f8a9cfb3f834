# A lumped bladed disk of 24 sectors with an under-platform damper on every blade, excited by an
# engine-order-3 travelling wave, tuned and with blade-stiffness mistuning drawn from one seeded
# random pattern at three spreads.
#
# The disk is tfd_fast.examples.bladed_disk: per sector a disk DOF (mass 2, spring 5 to ground,
# springs 10 to the neighbouring disk DOFs) and a blade DOF (mass 1 on a spring 1 to its disk DOF):
# 48 DOFs; the blade-dominated family lies between omega = 0.88 and 0.99, its 3-nodal-diameter
# pair at 0.949. Damper upd<i> joins the platforms of blades i and i + 1 (kd = 0.1). The force on
# blade i is cos(omega t - 2 pi 3 i / 24). Mistuning: blade stiffness k_b (1 + s p_i), p the
# zero-mean, unit-spread pattern of numpy default_rng(seed 1) (examples.mistuning_pattern); the
# columns amp_blade0 ... amp_blade23 give every blade's amplitude, amp_max the worst.
#
#   tfd run studies/bladed_disk.yaml --out results
#   tfd plot results/bladed_disk.parquet
study: bladed_disk
model: structure
method: hbm
structure: {example: bladed_disk, n_sectors: 24, engine_order: 3, seed: 1, damping_ratio: 0.01}
params:
  mistuning: [0.0, 0.02, 0.05]        # relative spread s of the blade stiffnesses
  all.mu_n0: 1.0                      # every damper's friction limit at rest
  omega: {start: 0.92, stop: 1.00, step: 0.005}
solver: {harmonics: 3}
plot:
  title: "24-sector bladed disk, EO 3: worst blade (top) and blade 0, by mistuning"
  x: omega
  panels: [amp_max, amp_blade0]
  curves: mistuning
