"""Wings point one way (issues 16 and 23): every import of tfd_fast goes down the wing order
(no import circle, no import upward); the input (study) and output (plots, tables) layers load
neither numba nor the physics kernels nor the runner; names come from tfd_fast.schema."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys
import tfd_fast.report.plots, tfd_fast.studies.study, tfd_fast.run.table
from tfd_fast.studies import study
for name in {studies!r}:
    study.load({root!r} + '/studies/' + name)
print(json.dumps(sorted(m for m in sys.modules
                        if m == 'numba' or m.startswith(('numba.', 'tfd_fast.')))))
"""


@pytest.mark.parametrize("studies", [[], ["fig04.yaml", "fig04_modes.yaml", "blade_tip_damper.yaml"]])
def test_plots_and_study_do_not_load_numba(studies):
    """A fresh interpreter that imports plots and study (and parses studies with plot, mode
    and structure sections) has not imported numba, a kernel, the solvers or the runner."""
    out = subprocess.run(
        [sys.executable, "-c", PROBE.format(studies=studies, root=str(ROOT))],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    loaded = json.loads(out.stdout.strip().splitlines()[-1])
    assert "numba" not in loaded
    for bad in ("tfd_fast.run.runner", "tfd_fast.solvers.ti", "tfd_fast.solvers.hbm", "tfd_fast._kernels"):
        assert bad not in loaded, loaded


def test_public_names_resolve_to_functions():
    """tfd.hbm and tfd.optimize are the functions (their modules live in the wings, so no name
    collides), and every name of __all__ resolves."""
    import tfd_fast as tfd
    import tfd_fast.design.optimize  # noqa: F401
    import tfd_fast.solvers.hbm  # noqa: F401

    assert callable(tfd.hbm) and tfd.hbm.__name__ == "hbm"
    assert callable(tfd.optimize) and tfd.optimize.__name__ == "optimize"
    for name in tfd.__all__:
        assert getattr(tfd, name) is not None
    with pytest.raises(AttributeError):
        tfd.no_such_name


def test_kernel_result_layout_comes_from_schema():
    """The shooting kernel's R_* indices and status codes are the positions in schema's tuples."""
    from tfd_fast import schema
    from tfd_fast._kernels import shooting
    from tfd_fast.solvers import ti as steady

    assert shooting.N_RESULT == len(schema.TI_RESULT)
    for i, name in enumerate(schema.TI_RESULT):
        assert getattr(shooting, "R_" + name.upper()) == i
    for i, name in enumerate(schema.TI_STATUSES):
        assert getattr(shooting, name.upper()) == i
        assert steady.STATUS[i] == name and name in steady.MESSAGES


def test_one_schema_object_everywhere():
    from tfd_fast import schema
    from tfd_fast.report import plots
    from tfd_fast.run import runner
    from tfd_fast.studies import structure as structure_study
    from tfd_fast.studies import study

    assert schema.schema_for is runner.schema_for
    assert schema.SCHEMA is structure_study.SCHEMA is study.SCHEMA
    assert plots.PARAM_COLUMNS is schema.PARAM_COLUMNS is runner.PARAM_COLUMNS
    assert study.PARAMS is schema.PARAMS


# the wings, lowest first: a module may import its own wing and the wings before it
WINGS = (
    ("errors", "schema", "_kernels"),
    ("system",),
    ("solvers",),
    ("design",),
    ("studies",),
    ("run",),
    ("report",),
    ("cli",),
)
PACKAGE = ROOT / "tfd_fast"


def _module(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path):
    """The tfd_fast modules that ``path`` imports, at the top or inside functions."""
    me = _module(path)
    package = me if path.name == "__init__.py" else me.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("tfd_fast.")}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            if not base.startswith("tfd_fast"):
                continue
            for alias in node.names:  # "from tfd_fast.run import runner" imports run.runner
                sub = f"{base}.{alias.name}"
                found.add(sub if (ROOT / (sub.replace(".", "/") + ".py")).exists() else base)
    return found - {"tfd_fast"}


def _graph():
    return {_module(p): _imports(p) for p in PACKAGE.rglob("*.py")}


def _wing(module):
    name = module.split(".")[1]
    for rank, names in enumerate(WINGS):
        if name in names:
            return rank
    raise AssertionError(f"{module} is in no wing of {WINGS}")


def test_no_import_runs_upward():
    upward = [
        f"{a} -> {b}"
        for a, targets in _graph().items()
        if a != "tfd_fast"
        for b in targets
        if _wing(b) > _wing(a)
    ]
    assert not upward, upward


def test_no_import_circle():
    graph = _graph()
    state = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                raise AssertionError("import circle: " + " -> ".join(trail + [node, nxt]))
            if nxt not in state:
                visit(nxt, trail + [node])
        state[node] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [])


def test_the_graph_check_sees_circles_and_upward_imports(tmp_path, monkeypatch):
    """The two checks above fail on a package with a circle and an upward import."""
    pkg = tmp_path / "tfd_fast"
    for wing in ("system", "solvers"):
        (pkg / wing).mkdir(parents=True)
        (pkg / wing / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "system" / "a.py").write_text("from tfd_fast.solvers import b\n")
    (pkg / "solvers" / "b.py").write_text("def f():\n    from tfd_fast.system.a import x\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", pkg)
    with pytest.raises(AssertionError, match="system.a -> tfd_fast.solvers.b"):
        test_no_import_runs_upward()
    with pytest.raises(AssertionError, match="import circle"):
        test_no_import_circle()
