"""What a user would otherwise write with scipy, for the accuracy-cost comparison:

- ``events``: solve_ivp on each joint state's smooth ODE with terminal events at the
  transitions (the joint law of DESIGN section 2), restarted in the next state, integrated from
  rest for a fixed number of periods; the amplitude from the last period sampled densely.
- ``tanh``: the joint law regularised into one smooth ODE (the slider slips at the rate
  0.5 (1 + tanh((|fn| - L) / (eps L))) of the joint motion when fn pushes along it), integrated
  the same way with a stiff method.

Both handle the one-DOF and the tunable model (y = w = 0 for one-DOF). Slow by design: they are
the baseline.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

STICK, SLIP_POS, SLIP_NEG, OPEN = range(4)


def _parts(p):
    tunable = "md" in p
    return (
        p["m"],
        p["c"],
        p["k"],
        p["f0"],
        p["kd"],
        p["mu_n0"],
        p["mu_gamma"],
        p.get("md", 1.0),
        p.get("kd1", 0.0),
        tunable,
    )


def _rhs(p, omega, state):
    m, c, k, f0, kd, mu_n0, g, md, kd1, tunable = _parts(p)

    def f(t, z):
        x, v, s, y, w = z
        u = x - y
        if state == STICK:
            fn, sd = kd * (u - s), 0.0
        elif state == OPEN:
            fn, sd = 0.0, v - w
        else:
            sign = 1.0 if state == SLIP_POS else -1.0
            fn, sd = sign * (mu_n0 + g * kd * u), (1.0 - sign * g) * (v - w)
        a = (f0 * math.cos(omega * t) - c * v - k * x - fn) / m
        ay = (fn - kd1 * y) / md if tunable else 0.0
        return [v, a, sd, w if tunable else 0.0, ay]

    return f


def _events(p, state):
    m, c, k, f0, kd, mu_n0, g, md, kd1, tunable = _parts(p)

    def limit(z):
        return mu_n0 + g * kd * (z[0] - z[3])

    if state == STICK:
        evs = [
            lambda t, z: kd * (z[0] - z[3] - z[2]) - limit(z),
            lambda t, z: -kd * (z[0] - z[3] - z[2]) - limit(z),
        ]
        nxt = [SLIP_POS, SLIP_NEG]
        dirs = [1, 1]
    elif state in (SLIP_POS, SLIP_NEG):
        sign = 1.0 if state == SLIP_POS else -1.0
        evs = [lambda t, z: sign * (z[1] - z[4]), lambda t, z: limit(z)]
        nxt = [STICK, OPEN]
        dirs = [-1, -1]
    else:
        evs = [lambda t, z: limit(z)]
        nxt = [None]
        dirs = [1]
    for e, d in zip(evs, dirs):
        e.terminal, e.direction = True, d
    return evs, nxt


def _enter(p, state, z):
    m, c, k, f0, kd, mu_n0, g, md, kd1, tunable = _parts(p)
    u = z[0] - z[3]
    limit = mu_n0 + g * kd * u
    if state == SLIP_POS:
        z[2] = u - limit / kd
    elif state == SLIP_NEG:
        z[2] = u + limit / kd
    elif state == OPEN:
        z[2] = u
    return z


def events_steady(p, omega, periods, method="DOP853", rtol=1e-8, samples=256):
    """Event-driven integration from rest; returns amp (and amp_tuner) of the last period."""
    T = 2 * math.pi / omega
    z = np.zeros(5)
    state = STICK if p["mu_n0"] > 0 else OPEN
    t, t_end = 0.0, periods * T
    last_t, last_x, last_y = [], [], []
    atol = rtol * 1e-2
    while t < t_end - 1e-12 * T:
        evs, nxt = _events(p, state)
        grid = t_end - T + T * np.arange(samples + 1) / samples
        t_eval = grid[grid >= t]
        t_eval = t_eval if t_eval.size else None  # only the last period is sampled
        sol = solve_ivp(
            _rhs(p, omega, state),
            (t, t_end),
            z,
            method=method,
            rtol=rtol,
            atol=atol,
            events=evs,
            t_eval=t_eval,
        )
        if t_eval is not None and np.size(sol.t):
            ys = np.asarray(sol.y)
            last_t.append(np.asarray(sol.t))
            last_x.append(ys[0])
            last_y.append(ys[3])
        hit = [i for i, te in enumerate(sol.t_events) if te.size]
        if sol.status == 1 and hit:
            i = min(hit, key=lambda j: sol.t_events[j][0])
            t = float(sol.t_events[i][0])
            z = sol.y_events[i][0].copy()
            nx = nxt[i]
            if nx is None:
                nx = SLIP_POS if z[1] - z[4] > 0 else SLIP_NEG
            state = nx
            z = _enter(p, state, z)
            # step off the event so it does not fire again at once
            t = np.nextafter(t, math.inf)
        else:
            t = t_end
    x = np.concatenate(last_x) if last_x else np.zeros(1)
    y = np.concatenate(last_y) if last_y else np.zeros(1)
    return {"amp": 0.5 * (x.max() - x.min()), "amp_tuner": 0.5 * (y.max() - y.min())}


def tanh_steady(p, omega, periods, eps=1e-2, method="LSODA", rtol=1e-8, samples=256):
    """The regularised joint law as one smooth ODE, from rest; amp of the last period."""
    m, c, k, f0, kd, mu_n0, g, md, kd1, tunable = _parts(p)

    def f(t, z):
        x, v, s, y, w = z
        u, ud = x - y, v - w
        limit = max(mu_n0 + g * kd * u, 1e-12 * abs(mu_n0) + 1e-300)
        fn = kd * (u - s)
        if mu_n0 + g * kd * u <= 0:
            sd, fn = ud, 0.0
        else:
            push = 1.0 if fn * ud > 0 else 0.0
            sd = push * 0.5 * (1.0 + math.tanh((abs(fn) - limit) / (eps * limit))) * ud
        a = (f0 * math.cos(omega * t) - c * v - k * x - fn) / m
        ay = (fn - kd1 * y) / md if tunable else 0.0
        return [v, a, sd, w if tunable else 0.0, ay]

    T = 2 * math.pi / omega
    grid = (periods - 1) * T + T * np.arange(samples + 1) / samples
    sol = solve_ivp(
        f, (0.0, periods * T), np.zeros(5), method=method, rtol=rtol, atol=rtol * 1e-2, t_eval=grid
    )
    x, y = sol.y[0], sol.y[3]
    return {"amp": 0.5 * (x.max() - x.min()), "amp_tuner": 0.5 * (y.max() - y.min())}
