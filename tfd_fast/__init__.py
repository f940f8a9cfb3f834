"""tfd-fast: steady-state responses of blades with friction dampers (Lee, Berger & Kim)."""
__version__ = "0.1.0"

from .hbm import Branch, hbm, hbm_branch, hbm_sweep  # noqa: E402
from .design import Peak, PeakError, PeakResult, peak  # noqa: E402
from .optimize import DesignError, Optimum, Robust, optimize  # noqa: E402
from .model import OneDof, Tunable, tuned_md  # noqa: E402
from .mode_synthesis import ModePeak, mode_peak  # noqa: E402
from .modes import NonlinearMode, linear_modes, nonlinear_mode  # noqa: E402
from .runner import load_table, table_metadata  # noqa: E402
from .structure import Contact, Structure  # noqa: E402
from .steady import SteadyState, TimeHistory, steady_state, sweep, time_history  # noqa: E402

__all__ = ["OneDof", "Tunable", "Structure", "Contact", "tuned_md", "SteadyState", "TimeHistory", "steady_state",
           "sweep", "time_history", "hbm", "hbm_sweep", "hbm_branch", "Branch",
           "table_metadata", "load_table", "__version__",
           "nonlinear_mode", "NonlinearMode", "linear_modes", "mode_peak", "ModePeak",
           "peak", "Peak", "PeakResult", "PeakError", "optimize", "Optimum", "Robust", "DesignError"]
