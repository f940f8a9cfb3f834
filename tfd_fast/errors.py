"""Every error class of tfd-fast, and the two checks every input layer shares.

Nothing here imports the rest of the package, so any module may raise these. Each error names
what is wrong (a parameter, a key, a file) so that the CLI can print it in one line.
"""

import difflib
import numbers


class ParameterError(ValueError):
    """A parameter value the model cannot take; ``name`` is the parameter."""

    def __init__(self, name, message):
        self.name = name
        super().__init__(message)


class ParameterTypeError(TypeError):
    """A parameter that is not a number; ``name`` is the parameter."""

    def __init__(self, name, message):
        self.name = name
        super().__init__(message)


class SettingError(ValueError):
    """A solver setting that cannot be used: ``key`` names it, ``reason`` says why."""

    def __init__(self, key, reason):
        self.key, self.reason = key, reason
        super().__init__(f"{key}: {reason}")


class StudyError(ValueError):
    """A study that cannot run: names the file, the key and the reason in one line."""

    def __init__(self, file, key, reason):
        self.file, self.key, self.reason = str(file), key, reason
        where = f"{self.file}: {key}: " if key else f"{self.file}: "
        super().__init__(where + reason)


class PlotError(ValueError):
    """A plot section that cannot be drawn (names the key)."""


class PeakError(ValueError):
    """No resonance peak can be located in the band (the reason says why)."""


class PeakSolverError(PeakError):
    """No peak was located because the solver failed (no converged start, a continuation that
    stopped), not because the band holds none: a design evaluation records it as failed."""


class DesignError(ValueError):
    """A design problem that cannot run: names the parameter (``key``) and the reason."""

    def __init__(self, key, reason):
        self.key, self.reason = key, reason
        super().__init__(f"{key}: {reason}" if key else reason)


class TableError(RuntimeError):
    """A table that cannot be used as asked (bad input: exit status 2)."""


class TableBusy(TableError):
    """Another run holds the table's lock."""


class RunError(TableError):
    """A run that cannot start or go on (one line for the user)."""


class EnvironmentFault(RuntimeError):
    """The machine, not the input: a folder that cannot be written, a full disk, a scheduler
    out of reach. One line for the user."""


def is_real(value) -> bool:
    """A real number (Python or numpy), not a bool: the one test every input check starts with
    (``True`` is an int to Python, never a stiffness to us)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def is_integer(value) -> bool:
    """An integer (Python or numpy), not a bool."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def suggest(word, choices) -> str:
    """' (did you mean 'x'?)' for the closest of ``choices`` to ``word``, or ''."""
    word, choices = str(word), list(choices)
    near = difflib.get_close_matches(word, choices, n=1)
    if not near:  # an abbreviation or a longer spelling: tol for tolerance
        near = [c for c in choices if len(c) >= 3 and (word.startswith(c) or c.startswith(word))]
    return f" (did you mean '{near[0]}'?)" if near else ""
