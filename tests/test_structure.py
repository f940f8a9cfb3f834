"""Structure and Contact: validation, the paper's models as Structures, reading files."""

import numpy as np
import pytest
import scipy.io

import tfd_fast as tfd
from tfd_fast.schema import C_LAW, LAW_JENKINS
from tfd_fast.system.model import ParameterError

FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, mu_n0=1.0, mu_gamma=0.01, md=0.111, kd1=0.05)


def chain(n=3):
    """A fixed-free spring chain: K tridiagonal, unit masses."""
    K = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    K[-1, -1] = 1.0
    return np.eye(n), K


def test_tunable_to_structure_holds_the_paper_equations():
    s = tfd.Tunable(**FIG11).to_structure()
    a = s.arrays()
    np.testing.assert_array_equal(a.M, np.diag([1.0, 0.111]))
    np.testing.assert_array_equal(a.K, np.diag([0.9, 0.05]))
    np.testing.assert_array_equal(a.C, np.diag([0.1, 0.0]))
    np.testing.assert_array_equal(a.W, [[1.0, -1.0]])  # u = x - y
    # kd, mu_n0, mu_gamma in the Jenkins columns, the law Jenkins (schema.C_LAW), nothing else
    np.testing.assert_array_equal(a.contact_params[:, :3], [[0.05, 1.0, 0.01]])
    assert a.contact_params[0, C_LAW] == LAW_JENKINS and not a.contact_params[0, 4:].any()
    np.testing.assert_array_equal(a.force_re, [1.0, 0.0])
    assert s.dof_names == ("blade", "tuner") and s.contact_names == ("joint",)


def test_one_dof_to_structure():
    p = {k: v for k, v in FIG11.items() if k not in ("md", "kd1")}
    a = tfd.OneDof(**p).to_structure().arrays()
    assert a.M.shape == (1, 1) and a.W.tolist() == [[1.0]] and a.force_im.tolist() == [0.0]


def test_contact_forms_and_complex_force():
    M, K = chain()
    s = tfd.Structure(
        M,
        K,
        force=[0, 0, 1j],
        contacts=[
            tfd.Contact(1.0, 0.5, dof=2, name="tip"),
            tfd.Contact(2.0, 0.1, dofs=(1, 2)),
            tfd.Contact(1.0, 0.2, w=[0.5, 0.0, 0.5]),
        ],
    )
    a = s.arrays()
    np.testing.assert_array_equal(a.W, [[0, 0, 1], [0, 1, -1], [0.5, 0, 0.5]])
    assert s.contact_names == ("tip", "c1", "c2")
    np.testing.assert_array_equal(a.force_im, [0, 0, 1])
    assert s.with_contact("tip", mu_n0=3.0).contacts[0].mu_n0 == 3.0
    assert s.contacts[0].mu_n0 == 0.5


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(M=np.ones((2, 3))), "M"),
        (dict(M=[[1.0, 0.1], [0.0, 1.0]]), "M"),  # not symmetric
        (dict(M=np.diag([1.0, -1.0])), "M"),  # not positive definite
        (dict(K=np.diag([1.0, -1.0])), "K"),
        (dict(K=np.eye(3)), "K"),  # wrong size
        (dict(force=[1.0, 2.0, 3.0]), "force"),
        (dict(contacts=[tfd.Contact(1.0, 1.0, w=[1.0])]), "w"),  # wrong length
        (dict(contacts=[tfd.Contact(1.0, 1.0, w=[0.0, 0.0])]), "w"),
        (dict(contacts=[tfd.Contact(1.0, 1.0, dof=5)]), "dof"),
        (dict(response=2), "response"),
        (dict(dof_names=("a", "a")), "dof_names"),
    ],
)
def test_bad_structures_name_the_culprit(kwargs, name):
    args = dict(M=np.eye(2), K=np.eye(2), force=[1.0, 0.0]) | kwargs
    with pytest.raises(ParameterError) as e:
        tfd.Structure(**args)
    assert e.value.name == name


def test_bad_contacts():
    with pytest.raises(ParameterError):
        tfd.Contact(-1.0, 1.0, dof=0)
    with pytest.raises(ParameterError):
        tfd.Contact(1.0, 1.0, mu_gamma=1.0, dof=0)
    with pytest.raises(ParameterError):
        tfd.Contact(1.0, 1.0)  # nowhere
    with pytest.raises(ParameterError):
        tfd.Contact(1.0, 1.0, dof=0, dofs=(0, 1))


@pytest.mark.parametrize("fmt", ["npz", "mat", "mtx"])
def test_from_file(tmp_path, fmt):
    M, K = chain()
    force = np.array([0.0, 0.0, 1.0])
    if fmt == "npz":
        path = tmp_path / "blade.npz"
        np.savez(path, M=M, K=K, force=force)
    elif fmt == "mat":
        path = tmp_path / "blade.mat"
        scipy.io.savemat(path, {"Mr": M, "K": K, "force": force})
    else:
        path = tmp_path / "blade"
        path.mkdir()
        scipy.io.mmwrite(path / "M.mtx", M)
        scipy.io.mmwrite(path / "K.mtx", K)
        scipy.io.mmwrite(path / "force.mtx", force.reshape(-1, 1))
    names = {"M": "Mr"} if fmt == "mat" else None
    s = tfd.Structure.from_file(path, [tfd.Contact(1.0, 1.0, dof=2)], names=names)
    np.testing.assert_array_equal(s.K, K)
    np.testing.assert_array_equal(s.M, M)
    np.testing.assert_array_equal(s.force.real, force)


def test_from_file_faults(tmp_path):
    with pytest.raises(FileNotFoundError):
        tfd.Structure.from_file(tmp_path / "missing.npz")
    np.savez(tmp_path / "noK.npz", M=np.eye(2))
    with pytest.raises(ParameterError) as e:
        tfd.Structure.from_file(tmp_path / "noK.npz")
    assert e.value.name == "K"
