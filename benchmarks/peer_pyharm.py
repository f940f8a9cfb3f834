"""Peer comparison with pyHarm (PyPI ``pyHarm-os``), kept out of tfd-fast's dependencies.

``run_peer()`` creates (or reuses) a separate virtual environment at benchmarks/peer/.venv,
pip-installs ``pyHarm-os==1.2.2`` there (it pulls jax, numba, jupyterlab, ...), runs
benchmarks/peer/run_pyharm.py with that environment's python in a subprocess and returns its
JSON. Nothing of pyHarm is imported into this process. The pip install is the only download.

On failure it returns {"ok": False, "stage": "install" | "import" | "run", "reason": ...}
instead of raising; on success {"ok": True, **json, "setup": {...}}.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PEER = Path(__file__).resolve().parent / "peer"
VENV = PEER / ".venv"
SCRIPT = PEER / "run_pyharm.py"
REQUIREMENT = "pyHarm-os==1.2.2"
MARKER = VENV / ".tfd-peer-complete"  # written once the install and an import check passed
TAIL_LINES = 25


def _python():
    return VENV / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _tail(text, n=TAIL_LINES):
    """The last ``n`` non-blank lines, less pip's notes about ignored --find-links/index
    locations, which can bury the error."""
    lines = [
        line
        for line in (text or "").strip().splitlines()
        if line.strip() and not line.startswith("WARNING: Location ")
    ]
    return "\n".join(lines[-n:])


def _fail(stage, reason):
    return {"ok": False, "stage": stage, "reason": reason}


class _Timeout(Exception):
    pass


def _call(cmd, deadline, cwd=None, env=None, budget=None):
    """Run ``cmd`` in its own process group; (returncode, stdout, stderr). Raises _Timeout
    (after killing the whole group) when the deadline passes."""
    left = deadline - time.monotonic()
    if left <= 0:
        raise _Timeout(f"the timeout of run_peer ran out before: {' '.join(map(str, cmd))}")
    proc = subprocess.Popen(
        [str(c) for c in cmd],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=left)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            proc.kill()
        out, err = proc.communicate()
        what = f"the {budget:g} s timeout of run_peer" if budget else "the timeout"
        raise _Timeout(
            f"{what} ran out after {left:.0f} s of: {' '.join(map(str, cmd))}\n{_tail(err) or _tail(out)}"
        )
    return proc.returncode, out, err


def _clean_env():
    """This environment without tfd-fast's venv (for venv creation and pip)."""
    return {
        k: v
        for k, v in os.environ.items()
        if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "__PYVENV_LAUNCHER__")
    }


def _peer_env(home):
    """Environment of the processes that import pyHarm: the peer venv first on the path, and
    pyHarm's settings/context files (written at import into $HOME/.pyHarm and ./.pyHarm)
    kept in the scratch folder."""
    env = _clean_env()
    env["HOME"] = str(home)
    env["PYHARM_CONTEXT_FILE"] = str(Path(home) / "context.json")
    env["PATH"] = os.pathsep.join([str(_python().parent), env.get("PATH", "")])
    return env


def _install(deadline, budget, env, cwd):
    """Create the venv and install pyHarm unless a complete one is there (``env``: for the
    import check). Returns (reused, seconds, failure-dict-or-None)."""
    if MARKER.exists() and _python().exists():
        try:
            if json.loads(MARKER.read_text()).get("requirement") == REQUIREMENT:
                return True, 0.0, None
        except (OSError, ValueError):
            pass
    t0 = time.monotonic()
    if VENV.exists():  # partial or stale: start again
        shutil.rmtree(VENV, ignore_errors=True)
    base = getattr(sys, "_base_executable", None) or sys.executable
    try:
        rc, out, err = _call([base, "-m", "venv", VENV], deadline, cwd=cwd, env=_clean_env(), budget=budget)
        if rc != 0:
            return (
                False,
                time.monotonic() - t0,
                _fail("install", f"python -m venv {VENV} failed (rc {rc}):\n{_tail(err) or _tail(out)}"),
            )
        rc, out, err = _call(
            [_python(), "-m", "pip", "install", "--no-input", "--progress-bar", "off", REQUIREMENT],
            deadline,
            cwd=cwd,
            env=_clean_env(),
            budget=budget,
        )
        if rc != 0:
            return (
                False,
                time.monotonic() - t0,
                _fail("install", f"pip install {REQUIREMENT} failed (rc {rc}):\n{_tail(err) or _tail(out)}"),
            )
        rc, out, err = _call(
            [_python(), "-c", "import jax, pyHarm; print(pyHarm.__version__)"],
            deadline,
            cwd=cwd,
            env=env,
            budget=budget,
        )
        if rc != 0:
            return (
                False,
                time.monotonic() - t0,
                _fail("import", f"import pyHarm failed in {VENV} (rc {rc}):\n{_tail(err) or _tail(out)}"),
            )
    except _Timeout as exc:
        return False, time.monotonic() - t0, _fail("install", str(exc))
    except OSError as exc:
        return False, time.monotonic() - t0, _fail("install", f"{type(exc).__name__}: {exc}")
    seconds = time.monotonic() - t0
    MARKER.write_text(
        json.dumps(
            {
                "requirement": REQUIREMENT,
                "install_seconds": seconds,
                "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            }
        )
    )
    return False, seconds, None


def run_peer(workdir=None, timeout=1800):
    """Install (once) and run the pyHarm peer benchmark; see the module docstring.

    workdir: scratch folder for the output JSON and pyHarm's files (default: a temporary
    folder, removed afterwards). timeout: seconds for install plus run together."""
    deadline = time.monotonic() + timeout
    own = workdir is None
    work = Path(tempfile.mkdtemp(prefix="tfd-peer-pyharm-") if own else workdir)
    try:
        work.mkdir(parents=True, exist_ok=True)
        home = work / "home"
        home.mkdir(exist_ok=True)
        env = _peer_env(home)
        reused, install_seconds, failure = _install(deadline, timeout, env, work)
        if failure:
            return failure
        out = work / "pyharm.json"
        if out.exists():
            out.unlink()
        t0 = time.monotonic()
        try:
            rc, stdout, stderr = _call([_python(), SCRIPT, out], deadline, cwd=work, env=env, budget=timeout)
        except _Timeout as exc:
            return _fail("run", str(exc))
        except OSError as exc:
            return _fail("run", f"{type(exc).__name__}: {exc}")
        run_seconds = time.monotonic() - t0
        if rc == 3:
            return _fail(
                "import", f"run_pyharm.py could not import pyHarm (rc 3):\n{_tail(stderr) or _tail(stdout)}"
            )
        if rc != 0:
            return _fail("run", f"run_pyharm.py failed (rc {rc}):\n{_tail(stderr) or _tail(stdout)}")
        try:
            result = json.loads(out.read_text())
        except (OSError, ValueError) as exc:
            return _fail("run", f"no readable output {out}: {type(exc).__name__}: {exc}\n{_tail(stderr)}")
        setup = {
            "venv": str(VENV),
            "requirement": REQUIREMENT,
            "reused_venv": reused,
            "install_seconds": install_seconds,
            "run_seconds": run_seconds,
        }
        return {"ok": True, **result, "setup": setup}
    except Exception as exc:  # noqa: BLE001 -- never raise into the benchmark suite
        return _fail("run", f"{type(exc).__name__}: {exc}")
    finally:
        if own:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    res = run_peer(*sys.argv[1:2])
    print(json.dumps(res, indent=2))
    sys.exit(0 if res.get("ok") else 1)
