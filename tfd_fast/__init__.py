"""tfd-fast: steady-state responses of blades with friction dampers (Lee, Berger & Kim).

The public names are imported on first use (PEP 562), so ``import tfd_fast.report.plots`` or
``tfd_fast.studies.study`` does not load numba and the physics kernels; ``tfd.sweep`` etc. work as before.
"""

import importlib

__version__ = "0.1.0"

# public name -> the module that defines it (the wings: system, solvers, design, run)
_PUBLIC = {
    "system.model": ("OneDof", "Tunable", "tuned_md"),
    "system.structure": ("Contact", "Structure"),
    "system.iwan": ("Iwan",),
    "system.gap": ("Gap",),
    "system.contact2d": ("Contact2D",),
    "solvers.ti": ("SteadyState", "TimeHistory", "steady_state", "sweep", "time_history"),
    "solvers.hbm": ("Branch", "hbm", "hbm_branch", "hbm_sweep"),
    "solvers.modes": ("NonlinearMode", "linear_modes", "nonlinear_mode"),
    "solvers.settings": ("HBMSettings", "ModeSettings", "TISettings"),
    "design.peak": ("Peak", "PeakResult", "peak"),
    "design.optimize": ("Optimum", "Robust", "design_chart", "optimize"),
    "design.synthesis": ("ModePeak", "mode_peak"),
    "run.table": ("load_table", "table_metadata"),
    "errors": ("DesignError", "ParameterError", "PeakError", "SettingError", "StudyError"),
}
_WHERE = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = [
    "OneDof",
    "Tunable",
    "Structure",
    "Contact",
    "Iwan",
    "Gap",
    "Contact2D",
    "tuned_md",
    "SteadyState",
    "TimeHistory",
    "steady_state",
    "sweep",
    "time_history",
    "hbm",
    "hbm_sweep",
    "hbm_branch",
    "Branch",
    "table_metadata",
    "load_table",
    "__version__",
    "nonlinear_mode",
    "NonlinearMode",
    "linear_modes",
    "mode_peak",
    "ModePeak",
    "peak",
    "Peak",
    "PeakResult",
    "PeakError",
    "optimize",
    "design_chart",
    "Optimum",
    "Robust",
    "DesignError",
    "TISettings",
    "HBMSettings",
    "ModeSettings",
    "SettingError",
    "ParameterError",
    "StudyError",
    "examples",
]


def __getattr__(name):
    if name == "examples":  # the example models, tfd.examples.cantilever_blade() etc.
        value = importlib.import_module(".system.examples", __name__)
        globals()[name] = value
        return value
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'tfd_fast' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
