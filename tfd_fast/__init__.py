"""tfd-fast: steady-state responses of blades with friction dampers (Lee, Berger & Kim).

The public names are imported on first use (PEP 562), so ``import tfd_fast.plots`` or
``tfd_fast.study`` does not load numba and the physics kernels; ``tfd.sweep`` etc. work as before.
"""
import importlib
import sys
import types

__version__ = "0.1.0"

# public name -> the module that defines it
_PUBLIC = {
    "hbm": ("Branch", "hbm", "hbm_branch", "hbm_sweep"),
    "design": ("Peak", "PeakError", "PeakResult", "peak"),
    "optimize": ("DesignError", "Optimum", "Robust", "optimize"),
    "model": ("OneDof", "Tunable", "tuned_md"),
    "mode_synthesis": ("ModePeak", "mode_peak"),
    "modes": ("NonlinearMode", "linear_modes", "nonlinear_mode"),
    "_table": ("load_table", "table_metadata"),
    "structure": ("Contact", "Structure"),
    "steady": ("SteadyState", "TimeHistory", "steady_state", "sweep", "time_history"),
    "settings": ("HBMSettings", "ModeSettings", "SettingError", "TISettings"),
}
_WHERE = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = ["OneDof", "Tunable", "Structure", "Contact", "tuned_md", "SteadyState", "TimeHistory", "steady_state",
           "sweep", "time_history", "hbm", "hbm_sweep", "hbm_branch", "Branch",
           "table_metadata", "load_table", "__version__",
           "nonlinear_mode", "NonlinearMode", "linear_modes", "mode_peak", "ModePeak",
           "peak", "Peak", "PeakResult", "PeakError", "optimize", "Optimum", "Robust", "DesignError",
           "TISettings", "HBMSettings", "ModeSettings", "SettingError"]


# public functions named like the module that defines them: they, not the module, are tfd.<name>
_SHADOWED = ("hbm", "optimize")


class _Package(types.ModuleType):
    """The package, with its submodules hbm and optimize kept from shadowing the functions."""

    def __setattr__(self, name, value):
        # the import system binds each imported submodule to its name in the package
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'tfd_fast' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
