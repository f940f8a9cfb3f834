# An example study: the tunable damper of the paper's Fig. 11 at four normal loads, both sweep
# directions. Run it with: tfd run studies/example.yaml
study: example
model: tunable
method: ti
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.05                # joint stiffness (Kd2 of the paper)
  kd1: 0.05               # tuner spring to ground (Kd1 of the paper)
  md: {tune: omega_b}         # paper Eq. 4: put the stuck tuner on the blade frequency
  mu_n0: [0.5, 1.0, 2.0, 5.0]
  mu_gamma: 0.01
  omega: {start: 0.7, stop: 1.2, step: 0.005}
solver: {sweep: both}
