"""The values a study file holds: read with every key checked once, numbers, ranges and axes.

Every study kind (paper models, structures, design studies) reads its file and its parameter
values through these, so a file error, a duplicate key or a bad range reads the same in all.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from tfd_fast.errors import StudyError, is_integer, is_real
from tfd_fast.errors import suggest as _suggest
from tfd_fast.studies.grid import STEP_DECIMALS, Range

# the finest step range: values are rounded to STEP_DECIMALS decimals, so finer steps repeat values
MIN_STEP = 10.0 ** (1 - STEP_DECIMALS)
# the finest {start, stop, num} spacing, relative to the values (float64 resolves about 2e-16)
MIN_SPACING = 1e-12


def read_yaml(path):
    """(document, text) of a YAML study file; StudyError (file, key, reason) for a file that
    cannot be read, a syntax error, or a key given twice (YAML would keep the last silently)."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise StudyError(path, None, "no such file") from None
    except OSError as e:
        raise StudyError(path, None, f"cannot read: {e.strerror}") from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        twice = _duplicate_key(node)
        if twice:
            key, first, again = twice
            raise StudyError(
                path,
                key,
                f"given twice, at line {first} and line {again} "
                "(YAML would silently keep the last): keep one",
            )
        doc = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(e, "problem", None) or "invalid YAML"
        raise StudyError(path, None, f"YAML syntax error{where}: {problem}") from None
    finally:
        loader.dispose()
    return doc, text


def _duplicate_key(node, path="", seen_nodes=None):
    """The first mapping key given twice in a YAML node tree: (dotted key, line, line), or None."""
    seen_nodes = set() if seen_nodes is None else seen_nodes
    if id(node) in seen_nodes:  # an alias of a node already walked
        return None
    seen_nodes.add(id(node))
    children = []
    if isinstance(node, yaml.MappingNode):
        lines = {}
        for k, v in node.value:
            name = k.value if isinstance(k, yaml.ScalarNode) else None
            key = f"{path}.{name}" if path else str(name)
            if name is not None and name in lines:
                return key, lines[name], k.start_mark.line + 1
            lines[name] = k.start_mark.line + 1
            children.append((key, v))
    elif isinstance(node, yaml.SequenceNode):
        children = [(f"{path}[{i}]", v) for i, v in enumerate(node.value)]
    for key, child in children:
        found = _duplicate_key(child, key, seen_nodes)
        if found:
            return found
    return None


def number(file, key, value):
    if not is_real(value):
        raise StudyError(file, key, f"expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise StudyError(file, key, f"must be finite, got {value!r}")
    return value


def value_range(file, key, spec):
    unknown = set(spec) - {"start", "stop", "step", "num", "log"}
    if unknown:
        bad = sorted(unknown)[0]
        raise StudyError(
            file, f"{key}.{bad}", "unknown range key" + _suggest(bad, ["start", "stop", "step", "num", "log"])
        )
    if spec.get("log", False):
        return _log_range(file, key, spec)
    for need in ("start", "stop"):
        if need not in spec:
            raise StudyError(file, key, f"a range needs '{need}'")
    if ("step" in spec) == ("num" in spec):
        raise StudyError(file, key, "a range needs exactly one of 'step' or 'num'")
    start = number(file, f"{key}.start", spec["start"])
    stop = number(file, f"{key}.stop", spec["stop"])
    if "step" in spec:
        step = number(file, f"{key}.step", spec["step"])
        if step <= 0:
            raise StudyError(file, f"{key}.step", f"must be > 0, got {step!r}")
        if stop < start:
            raise StudyError(file, key, f"empty range: stop {stop!r} < start {start!r}")
        if step < MIN_STEP:
            raise StudyError(
                file,
                f"{key}.step",
                f"must be >= {MIN_STEP} (grid values are rounded to {STEP_DECIMALS} decimals), got {step!r}",
            )
        n = int(math.floor((stop - start) / step * (1 + 1e-12) + 1e-9)) + 1
        # values are computed on demand (grid.Range), never all at once: rounding keeps them
        # exact-looking (0.92 + 3 * 0.01 is 0.9500000000000001)
        return Range("step", start, stop, step, n)
    num = spec["num"]
    if not is_integer(num) or num < 1:
        raise StudyError(file, f"{key}.num", f"must be an integer >= 1, got {num!r}")
    if num > 1 and stop < start:
        raise StudyError(file, key, f"empty range: stop {stop!r} < start {start!r}")
    if num > 1 and not (stop - start) / (num - 1) > MIN_SPACING * max(abs(start), abs(stop)):
        raise StudyError(
            file,
            key,
            f"{num} values from {start!r} to {stop!r} are not distinct "
            "numbers (give a single value, or a wider range)",
        )
    return Range("num", start, stop, None, num)


def _log_range(file, key, spec):
    """{start, stop, num, log: true}: num values spaced evenly in log (amplitude axes)."""
    if spec["log"] is not True or "step" in spec or "num" not in spec:
        raise StudyError(file, key, "a log range is {start, stop, num, log: true}")
    start = number(file, f"{key}.start", spec.get("start"))
    stop = number(file, f"{key}.stop", spec.get("stop"))
    num = spec["num"]
    if not is_integer(num) or num < 2:
        raise StudyError(file, f"{key}.num", f"must be an integer >= 2, got {num!r}")
    if not 0 < start < stop:
        raise StudyError(file, key, f"a log range needs 0 < start < stop, got {start!r}, {stop!r}")
    return tuple(float(v) for v in np.round(np.geomspace(start, stop, num), 12))


def _tune(file, key, spec):
    """Tuning rules for md: {tune: omega_b}, {tune: <omega_d>} or {tune: [<omega_d>, ...]}."""
    if set(spec) != {"tune"}:
        raise StudyError(
            file,
            key,
            "a tuned mass is written {tune: omega_b}, {tune: <omega_d>} or {tune: [<omega_d>, ...]}",
        )
    targets = spec["tune"] if isinstance(spec["tune"], list) else [spec["tune"]]
    if not targets:
        raise StudyError(file, f"{key}.tune", "an empty list gives no grid")
    rules = []
    for i, target in enumerate(targets):
        where = f"{key}.tune" + (f"[{i}]" if isinstance(spec["tune"], list) else "")
        if target == "omega_b":
            rules.append(("tune", "omega_b"))
            continue
        value = number(file, where, target)
        if value <= 0:
            raise StudyError(file, where, f"a tuning frequency must be > 0, got {value!r}")
        rules.append(("tune", value))
    return tuple(rules)


def axis(file, key, value):
    """A parameter value: a tuple of candidates (one or more), or a tuning rule for md."""
    if isinstance(value, dict):
        if "tune" in value:
            if key.split(".")[-1] != "md":
                raise StudyError(file, key, "only md can be tuned ({tune: ...})")
            return _tune(file, key, value)
        return value_range(file, key, value)
    if isinstance(value, list):
        if not value:
            raise StudyError(file, key, "an empty list gives no grid")
        return tuple(number(file, f"{key}[{i}]", v) for i, v in enumerate(value))
    return (number(file, key, value),)


# the top-level keys every study kind takes; each kind adds its own sections
COMMON_TOP_KEYS = ("study", "model", "method", "description", "params", "cases", "solver")
# model: structure, the user's own structure (studies/structure.py parses its sections)
STRUCTURE = "structure"
STRUCTURE_KEYS = (STRUCTURE, "contacts")


def parse_top(f, doc, top_keys, required, kind="study", models=(), other=()):
    """The top-level keys of a study file: a mapping, every key known, the required ones
    present, a plain study name and a known model; (study name, model name)."""
    if not isinstance(doc, dict):
        raise StudyError(f, None, f"a {kind} is a mapping with keys " + ", ".join(top_keys))
    for key in doc:
        if key not in top_keys:
            raise StudyError(f, key, "unknown key" + _suggest(key, top_keys))
    for key in required:
        if key not in doc:
            raise StudyError(f, key, "missing")
    name = doc["study"]
    if not isinstance(name, str) or not name or any(c in name for c in "/\\:") or name.startswith("."):
        raise StudyError(f, "study", f"must be a plain name for the table file, got {name!r}")
    model = doc["model"]
    if model not in models and model not in other:
        known = list(models) + list(other)
        raise StudyError(
            f,
            "model",
            f"unknown model {model!r}, expected "
            + ", ".join(known[:-1])
            + f" or {known[-1]}"
            + _suggest(model, known),
        )
    return name, model


def named_entries(f, key, raw, what):
    """The entries of a list section of named mappings (cases, contacts): (index, where,
    entry, name) each; StudyError for a list that is empty or not one, an entry without a
    name, or a name given twice."""
    if not isinstance(raw, list) or not raw:
        raise StudyError(f, key, f"expected a non-empty list of {what}s")
    seen = set()
    for i, entry in enumerate(raw):
        where = f"{key}[{i}]"
        if not isinstance(entry, dict) or "name" not in entry:
            raise StudyError(f, where, f"each {what} is a mapping with a 'name'")
        name = entry["name"]
        if name in seen:
            raise StudyError(f, f"{where}.name", f"{what} name {name!r} is used twice")
        seen.add(name)
        yield i, where, entry, name
