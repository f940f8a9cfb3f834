"""Layers point one way (issue 16): the input (study) and output (plots, tables) layers load
neither numba nor the physics kernels nor the runner; names come from tfd_fast.schema."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys
import tfd_fast.plots, tfd_fast.study, tfd_fast._table
from tfd_fast import study
for name in {studies!r}:
    study.load({root!r} + '/studies/' + name)
print(json.dumps(sorted(m for m in sys.modules
                        if m == 'numba' or m.startswith(('numba.', 'tfd_fast.')))))
"""


@pytest.mark.parametrize("studies", [[], ["fig04.yaml", "fig04_modes.yaml", "blade_tip_damper.yaml"]])
def test_plots_and_study_do_not_load_numba(studies):
    """A fresh interpreter that imports plots and study (and parses studies with plot, mode
    and structure sections) has not imported numba, a kernel, the solvers or the runner."""
    out = subprocess.run([sys.executable, "-c", PROBE.format(studies=studies, root=str(ROOT))],
                         capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert "numba" not in loaded
    for bad in ("tfd_fast.runner", "tfd_fast.steady", "tfd_fast.hbm", "tfd_fast._kernels"):
        assert bad not in loaded, loaded


def test_public_names_still_resolve():
    """The lazy package still gives tfd.hbm and tfd.optimize as the functions, not modules."""
    import tfd_fast as tfd
    import tfd_fast.hbm  # noqa: F401  (binding the submodule must not shadow the function)
    import tfd_fast.optimize  # noqa: F401
    assert callable(tfd.hbm) and tfd.hbm.__name__ == "hbm"
    assert callable(tfd.optimize) and tfd.optimize.__name__ == "optimize"
    for name in tfd.__all__:
        assert getattr(tfd, name) is not None
    with pytest.raises(AttributeError):
        tfd.no_such_name


def test_kernel_result_layout_comes_from_schema():
    """The shooting kernel's R_* indices and status codes are the positions in schema's tuples."""
    from tfd_fast import schema, steady
    from tfd_fast._kernels import shooting
    assert shooting.N_RESULT == len(schema.TI_RESULT)
    for i, name in enumerate(schema.TI_RESULT):
        assert getattr(shooting, "R_" + name.upper()) == i
    for i, name in enumerate(schema.TI_STATUSES):
        assert getattr(shooting, name.upper()) == i
        assert steady.STATUS[i] == name and name in steady.MESSAGES


def test_one_schema_object_everywhere():
    from tfd_fast import plots, runner, schema, study, structure_study
    assert runner.SCHEMA is schema.SCHEMA is structure_study.SCHEMA is study.SCHEMA
    assert plots.PARAM_COLUMNS is schema.PARAM_COLUMNS is runner.PARAM_COLUMNS
    assert study.PARAMS is schema.PARAMS
