# A user's reduced FE model in SI units: a clamped steel strip, 0.5 m x 40 mm x 4 mm, 8
# Euler-Bernoulli elements (16 DOFs, tfd_fast.system.examples.fe_beam), a friction contact to
# ground on the deflection of node 2 (kd = 5e7 N/m), a 0.2 N force on the tip. The first bending
# mode is at 84 rad/s with the contact free and 129 rad/s with it stuck; the friction limit at rest
# mu_n0 (N) moves the resonance between them and damps it on the way (harmonic balance, 5
# harmonics). tfd run studies/fe_beam.yaml --out results
study: fe_beam
model: structure
method: hbm
structure: {example: fe_beam, n_elements: 8}
params:
  root.mu_n0: [0.2, 1.0, 8.0]         # the contact's friction limit at rest, N
  omega: {start: 70.0, stop: 150.0, step: 1.0}   # rad/s
solver: {harmonics: 5}
plot:
  title: "Clamped FE beam (SI): tip amplitude by the friction limit at rest"
  x: omega
  panels: [amp_w8]
  curves: mu_n0_root
