"""tfd-fast: steady-state responses of blades with friction dampers (Lee, Berger & Kim)."""
from .model import OneDof, Tunable, tuned_md
from .steady import SteadyState, TimeHistory, steady_state, sweep, time_history

__version__ = "0.1.0"
__all__ = ["OneDof", "Tunable", "tuned_md", "SteadyState", "TimeHistory", "steady_state",
           "sweep", "time_history", "__version__"]
