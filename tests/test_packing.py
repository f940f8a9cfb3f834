"""One packing path from a model to the kernels' arrays, held by the model (issue 23)."""

import gc
import pickle
import weakref

import pytest
from conftest import one_dof

import tfd_fast as tfd
from tfd_fast.solvers.packing import packed


def test_a_thousand_solved_models_are_not_kept_alive():
    """Structures solved once by time integration and harmonic balance, then dropped, are
    gone: no cache of the solvers holds a user's model (an identity-keyed lru_cache did)."""
    refs = []
    for i in range(1000):
        s = one_dof(mu_n0=0.5 + 1e-3 * i).to_structure()
        r = tfd.steady_state(s, 0.98) if i % 2 else tfd.hbm(s, 0.98)
        assert r.status == "ok"
        refs.append(weakref.ref(s))
    paper = one_dof(mu_n0=0.7)
    tfd.nonlinear_mode(paper, [0.5, 1.0])
    refs.append(weakref.ref(paper))
    del s, paper, r
    gc.collect()
    alive = sum(ref() is not None for ref in refs)
    assert alive == 0, f"{alive} of {len(refs)} models still alive"


def test_every_solver_shares_one_pack_and_pickles_without_it():
    model = one_dof(mu_n0=1.0)
    tfd.steady_state(model, 0.98)
    pk = packed(model)
    tfd.hbm(model, 0.98)
    assert packed(model) is pk and pk.ti is pk.ti  # computed once, on first use
    again = pickle.loads(pickle.dumps(model))
    assert again == model and "_packed" not in vars(again)
    assert tfd.steady_state(again, 0.98).amp == tfd.steady_state(model, 0.98).amp


def test_anything_else_is_refused_in_one_message():
    for solve in (tfd.steady_state, tfd.hbm):
        with pytest.raises(TypeError, match="model must be a Structure, OneDof or Tunable"):
            solve({"m": 1.0}, 0.98)
