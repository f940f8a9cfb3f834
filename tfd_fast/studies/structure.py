"""Studies of the user's own structure: ``model: structure`` (DESIGN sections 4 and 7).

    study: blade
    model: structure
    method: [ti, hbm]
    structure:                  # where M, K, C, force come from: exactly one of
      file: blade.npz           #   a .npz / .mat file or a folder of Matrix Market files
                                #   (relative to the study file), optional names: {M: Mr, ...}
      # M: [[...]], K: ..., C: ..., force: [...], force_im: [...]   inline matrices, or
      # example: bladed_disk    a generator of tfd_fast.system.examples, with its arguments beside it
      dof_names: [inner, mid, tip]   # file and inline: names for columns and contacts
      response: tip                  # the DOF whose response is amp (default the first), or
                                     # weights over the DOFs ([0, 0.5, 0.5]) or, for a file, the
                                     # name of such a vector in it (T_tip): see Structure
    contacts:                   # file and inline: the Jenkins contacts, each with a name and
      - {name: tip, dof: tip, kd: 0.03, mu_n0: 0.5, mu_gamma: 0.0}   # one of dof, dofs, w
      # - {name: root, law: iwan, dof: mid, kt: 0.03, fs: 0.5, chi: -0.5, beta: 0.0, sliders: 20}
      # - {name: stop, law: gap, dof: tip, k: 5.0, gap: 0.2, two_sided: false}
      # - {name: pad, law: contact2d, dof_t: tip, dof_n: mid, kt: 1.0, kn: 2.0, mu: 0.5, n0: 0.3}
    params:                     # grid axes (a number, a list or a range) and fixed values:
      omega: {start: 0.8, stop: 1.2, num: 41}    # required
      force_scale: [0.5, 1.0]                    # multiplies the force vector (default 1)
      tip.mu_n0: [0.2, 0.5, 1.0]                 # <contact>.<kd | mu_n0 | mu_gamma>
                                                 # (an iwan contact: <kt | fs | chi | beta | sliders>,
                                                 # a gap: <k | gap>, a contact2d:
                                                 # <kt | kn | mu | n0>)
      all.kd: 0.05                               # every contact (a named one wins over all)
      mistuning: [0.0, 0.02]                     # example: any numeric generator argument

``cases:`` may set any of these, and (examples) non-numeric generator arguments too (``{name:
tuned, tuner: true}``). Columns beyond DESIGN section 4: ``force_scale``; every given scalar
generator argument; per contact ``kd_<c>, mu_n0_<c>, mu_gamma_<c>, e_friction_<c>,
stick_fraction_<c>`` (an iwan contact's sliders are contacts ``<c>_0, <c>_1, ...``, and the
element has ``kt_<c>, fs_<c>, chi_<c>, beta_<c>, sliders_<c>, e_friction_<c>``; a gap has
``k_<c>, gap_<c>`` in place of the Jenkins fields, and its stick_fraction_<c> is the share of the
period it is pressed; a contact2d has ``kt_<c>, kn_<c>, mu_<c>, n0_<c>, separated_fraction_<c>``,
``n_mean_<c>, n_amp_h1_<c>`` (its normal force N's mean and its first harmonic's amplitude over the
period) and its two rows' columns, the tangential ``e_friction_<c>, stick_fraction_<c>`` and the
normal ``e_friction_<c>_n, stick_fraction_<c>_n``, the share closed; methods ti and hbm); per DOF
``amp_<dof>, offset_<dof>`` (up to MAX_NAMED_DOFS DOFs), and for every model the list columns
``amps, offsets`` (every DOF's, in the order of the table metadata's ``dof_names``);
``amp_max, amp_max_dof``: the largest amplitude of any DOF and its
name (a mistuned disk's worst blade). The paper's columns hold what they mean where a structure
has it: ``kd, mu_n0, mu_gamma`` where every contact shares the value, ``f0, md, kd1`` where the
study gives a generator argument of that name, ``amp_tuner, offset_tuner`` of a DOF named
``tuner``; null otherwise. DOF and contact names are identifiers (letters, digits, _).
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pyarrow as pa

from tfd_fast.errors import ParameterError, ParameterTypeError, StudyError, is_integer, is_real
from tfd_fast.errors import suggest as _suggest
from tfd_fast.schema import SCHEMA
from tfd_fast.studies.values import axis, named_entries
from tfd_fast.system import examples
from tfd_fast.system.contact2d import Contact2D
from tfd_fast.system.gap import Gap
from tfd_fast.system.iwan import Iwan
from tfd_fast.system.structure import (
    ALL_CONTACTS,
    CONTACT_FIELDS,
    FILE_KEYS,
    Contact,
    Structure,
    contact_changes,
    file_arrays,
    matrices_of,
)

STRUCTURE = "structure"
FORCE_SCALE = "force_scale"
EXAMPLES = {
    "cantilever_blade": examples.cantilever_blade,
    "bladed_disk": examples.bladed_disk,
    "fe_beam": examples.fe_beam,
}
MATRIX_KEYS = ("M", "K", "C", "force", "force_im")
COMMON_KEYS = ("dof_names", "response")
# a contact's law and its fields (DESIGN section 10): the paper's Jenkins joint, Segalman's
# Iwan element (tfd.Iwan), which the structure holds as its sliders, or a gap (tfd.Gap); every
# field can be an axis (<contact>.<field>); a gap's two_sided is a flag of its entry
IWAN_FIELDS = ("kt", "fs", "chi", "beta", "sliders")
GAP_FIELDS = ("k", "gap")
CONTACT2D_FIELDS = ("kt", "kn", "mu", "n0")
LAWS = {"jenkins": CONTACT_FIELDS, "iwan": IWAN_FIELDS, "gap": GAP_FIELDS, "contact2d": CONTACT2D_FIELDS}
# the entry keys of a law beside its fields: not axes
LAW_FLAGS = {"gap": ("two_sided",)}
# the fields an element of the law cannot do without
REQUIRED = {
    "jenkins": ("kd", "mu_n0"),
    "iwan": ("kt", "fs"),
    "gap": ("k", "gap"),
    "contact2d": CONTACT2D_FIELDS,
}
WHERE_KEYS = ("dof", "dofs", "w")
# where a law's element acts, if not on one direction: a contact2d on two
LAW_WHERE = {"contact2d": ("dof_t", "dofs_t", "w_t", "dof_n", "dofs_n", "w_n")}
SEPARATED = "separated_fraction"
# a contact2d's normal force N over the period: its mean and its first harmonic's amplitude
NORMAL_FORCE = ("n_mean", "n_amp_h1")
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
# the paper's parameter columns a generator argument of the same name fills (schema.PARAM_COLUMNS)
PAPER_ARGS = ("m", "c", "k", "f0", "md", "kd1")
AMP_MAX = "amp_max"
TUNER = "tuner"  # the DOF whose amplitude is the paper's amp_tuner column
# every DOF's amplitude and offset in one list column each, in the layout's DOF order (the
# table's metadata says it: runner.metadata's dof_names); a structure of at most
# MAX_NAMED_DOFS DOFs also has its amp_<dof>, offset_<dof> columns (a 200-DOF model's 400
# columns would be most of its table: issue 27)
DOF_LISTS = ("amps", "offsets")
MAX_NAMED_DOFS = 64


@dataclass(frozen=True)
class Layout:
    """The columns a structure study adds: DOF and contact names (the union over the grid, in
    order of appearance) and the scalar generator arguments with their arrow types."""

    dofs: tuple
    contacts: tuple
    args: tuple  # (name, pyarrow type)
    elements: tuple = ()  # the Iwan elements' names: their fields and summed friction work
    gaps: tuple = ()  # the gaps' names: their fields in place of the Jenkins ones
    pairs: tuple = ()  # the contact2d elements' names: their fields, their separated share

    @property
    def named_dofs(self):
        """The DOFs with their own amp_<dof>, offset_<dof> columns: all, up to MAX_NAMED_DOFS."""
        return self.dofs if len(self.dofs) <= MAX_NAMED_DOFS else ()

    def contact_fields(self, c):
        """The parameter columns of the structure's contact c: its law's fields (a contact2d's
        on its tangential row, none on its normal row <c>_n)."""
        if c in self.gaps:
            return GAP_FIELDS
        if c in self.pairs:
            return CONTACT2D_FIELDS
        if c.endswith("_n") and c[:-2] in self.pairs:
            return ()
        return CONTACT_FIELDS

    def fields(self):
        out = [(FORCE_SCALE, pa.float64())] + list(self.args)
        out += [(f"{p}_{e}", pa.float64()) for e in self.elements for p in (*IWAN_FIELDS, "e_friction")]
        out += [(f"{p}_{c}", pa.float64()) for c in self.contacts for p in self.contact_fields(c)]
        out += [(f"{p}_{c}", pa.float64()) for c in self.pairs for p in (SEPARATED, *NORMAL_FORCE)]
        # a DOF named tuner fills the paper's amp_tuner, offset_tuner (schema.SCHEMA)
        out += [(f"{p}_{d}", pa.float64()) for d in self.named_dofs for p in ("amp", "offset") if d != TUNER]
        out += [(name, pa.list_(pa.float64())) for name in DOF_LISTS]
        out += [(f"{p}_{c}", pa.float64()) for c in self.contacts for p in ("e_friction", "stick_fraction")]
        # the largest amplitude of any DOF and its name: a mistuned disk's worst blade
        return out + [(AMP_MAX, pa.float64()), (AMP_MAX + "_dof", pa.string())]


class _ParamNames(tuple):
    """The params keys a structure study takes; ``in`` also accepts <contact>.<field> patterns
    (whether the contact exists is checked when the structures are built)."""

    def __contains__(self, key):
        if tuple.__contains__(self, key):
            return True
        name, dot, field = str(key).partition(".")
        return bool(dot) and any(field in fields for fields in LAWS.values()) and bool(NAME.match(name))


@dataclass(frozen=True)
class Source:
    """Where a study's structure comes from, validated, plus its column layout (``checked``)."""

    path: str  # the study file, for messages
    kind: str  # file | matrices | example
    arrays: dict | None = None  # M, K, C, force (file and matrices)
    data_file: str | None = None
    data_hash: str | None = None
    contacts: tuple = ()  # (name, {field: value}, where) per contact (file and matrices)
    dof_names: tuple | None = None
    response: object = 0
    example: str | None = None
    fixed_args: dict | None = None  # generator arguments written in the structure section
    layout: Layout | None = None

    # -- parsing -------------------------------------------------------------------------------

    @property
    def params(self):
        """The params keys this source takes (see _ParamNames)."""
        names = ["omega", FORCE_SCALE] + [f"{ALL_CONTACTS}.{p}" for p in CONTACT_FIELDS]
        names += [f"{c[0]}.{p}" for c in self.contacts for p in LAWS[c[1].get("law", "jenkins")]]
        if self.kind == "example":
            names += [p for p in _generator_params(self.example) if p not in self.fixed_args]
        return _ParamNames(names)

    def case_value(self, f, where, key, value):
        """A case's value: a generator argument may be any YAML scalar or list, the rest are
        numbers as in params."""
        if (
            self.kind == "example"
            and key in _generator_params(self.example)
            and (isinstance(value, (bool, str, list)) or value is None)
        ):
            return (tuple(value) if isinstance(value, list) else value,)
        return axis(f, where, value)

    def check_axes(self, f, axes):
        for key, values in axes.items():
            if isinstance(values[0], tuple):  # an axis of tuning rules {tune: ...}
                raise StudyError(
                    f,
                    f"params.{key}",
                    "{tune: ...} is for model tunable; a "
                    "structure's tuner is tuned by its generator (md omitted)",
                )

    def checked(self, f, axes, cases):
        """Build the structure of every grid combination once (bad values stop here, with the
        key they came from) and return this source with its column layout."""
        keys = list(axes)
        dofs, contacts, args = {}, {}, {}
        for values in itertools.product(*(_to_check(k, v) for k, v in axes.items())):
            for i, (cname, overrides) in enumerate(cases or [(None, {})]):
                params = {**dict(zip(keys, values)), **overrides}
                structure = self._build(params, _origin(overrides, i))
                dofs.update(dict.fromkeys(structure.dof_names))
                contacts.update(dict.fromkeys(structure.contact_names))
                for name, v in self._args(params).items():
                    kind = _arrow_type(v)
                    if kind is not None and name not in PAPER_ARGS:
                        args.setdefault(name, kind)
        elements = tuple(c[0] for c in self.contacts if c[1].get("law") == "iwan")
        gaps = tuple(c[0] for c in self.contacts if c[1].get("law") == "gap")
        pairs = tuple(c[0] for c in self.contacts if c[1].get("law") == "contact2d")
        layout = Layout(tuple(dofs), tuple(contacts), tuple(args.items()), elements, gaps, pairs)
        self._check_names(f, layout)
        return replace(self, layout=layout)

    def _check_names(self, f, layout):
        base = set(SCHEMA.names)
        for what, names in (("DOF", layout.dofs), ("contact", layout.contacts)):
            for name in names:
                if not NAME.match(name):
                    raise StudyError(
                        f,
                        "structure.dof_names" if what == "DOF" else "contacts",
                        f"{what} name {name!r} is not an identifier (letters, "
                        "digits and _): it names columns",
                    )
        if ALL_CONTACTS in layout.contacts:
            raise StudyError(
                f,
                "contacts",
                f"{ALL_CONTACTS!r} is reserved (params {ALL_CONTACTS}.<field> sets every contact)",
            )
        seen = set()
        for name, _ in layout.fields():
            if name in seen or name in base:
                raise StudyError(
                    f,
                    "structure",
                    f"column {name!r} would be written twice: rename the DOF, contact or argument behind it",
                )
            seen.add(name)

    # -- building ------------------------------------------------------------------------------

    def build(self, params) -> Structure:
        """The Structure of one grid line's params (validated already by ``checked``)."""
        return self._build(params, lambda key: f"params.{key}")

    def _args(self, params):
        if self.kind != "example":
            return {}
        gen = _generator_params(self.example)
        args = dict(self.fixed_args)
        args.update({k: _int_if_whole(self.example, k, v) for k, v in params.items() if k in gen})
        return args

    def _build(self, params, origin):
        f = self.path
        if self.kind == "example":
            args = self._args(params)
            try:
                structure = EXAMPLES[self.example](**args)
            except (ParameterError, ParameterTypeError) as e:
                key = (
                    origin(e.name)
                    if e.name in params
                    else (f"structure.{e.name}" if e.name in self.fixed_args else "structure.example")
                )
                raise StudyError(f, key, str(e)) from None
        else:
            structure = self._from_arrays(params, origin)
        structure = self._set_contacts(structure, params, origin)
        scale = params.get(FORCE_SCALE, 1.0)
        return structure if scale == 1.0 else structure.with_force(scale)

    def _from_arrays(self, params, origin):
        f, a = self.path, self.arrays
        n = a["M"].shape[0] if np.ndim(a["M"]) == 2 else 1
        contacts = []
        try:
            changes = self._changes(params)
        except ParameterError as e:
            raise StudyError(f, origin(e.name), str(e)) from None
        for i, (name, spec, _) in enumerate(self.contacts):
            if spec.get("law") in ELEMENTS:
                contacts.append(self._element(i, name, spec, params, changes[name], origin))
                continue
            values = {p: spec.get(p) for p in ("dof", "dofs", "w", "kd", "mu_n0", "mu_gamma")}
            given = {}
            for p, key in changes[name].items():
                values[p], given[p] = params[key], origin(key)
            for p in REQUIRED["jenkins"]:
                if values[p] is None:
                    raise StudyError(
                        f, f"contacts[{i}].{p}", f"missing (give it here or as params {name}.{p})"
                    )
            try:
                c = Contact(
                    values["kd"],
                    values["mu_n0"],
                    values["mu_gamma"] or 0.0,
                    w=values["w"],
                    dof=values["dof"],
                    dofs=values["dofs"],
                    name=name,
                )
                c.weights(n)
            except (ParameterError, ParameterTypeError) as e:
                raise StudyError(f, given.get(e.name, f"contacts[{i}].{e.name}"), str(e)) from None
            contacts.append(c)
        try:
            return Structure(
                a["M"],
                a["K"],
                C=a.get("C"),
                force=a.get("force"),
                contacts=contacts,
                dof_names=self.dof_names,
                response=self.response,
            )
        except (ParameterError, ParameterTypeError) as e:
            if e.name in COMMON_KEYS:
                raise StudyError(f, f"structure.{e.name}", str(e)) from None
            if self.kind == "file":
                raise StudyError(f, "structure.file", f"{self.data_file}: {e}") from None
            raise StudyError(f, f"structure.{e.name}", str(e)) from None

    def _changes(self, params):
        """{contact: {field: the params key that sets it}} of the study's own contacts
        (contact_changes: <contact>.<field>, all.<field> and bare fields, by each law's fields)."""
        laws = {name: LAWS[spec.get("law", "jenkins")] for name, spec, _ in self.contacts}
        return contact_changes(list(laws), params, laws)

    def _element(self, i, name, spec, params, changes, origin):
        """The element (tfd.Iwan, tfd.Gap, tfd.Contact2D) of contacts[i] at these params: each
        field from the params key that sets it (``changes``: <name>.<field>, all.<field> or the
        bare field; contact_changes refused a field its law lacks), else the study's entry."""
        law = spec["law"]
        for p in REQUIRED[law]:
            if p not in spec and p not in changes:
                raise StudyError(
                    self.path, f"contacts[{i}].{p}", f"missing (give it here or as params {name}.{p})"
                )
        try:
            return ELEMENTS[law](name, spec, params, changes)
        except (ParameterError, ParameterTypeError) as e:
            key = changes.get(e.name)
            raise StudyError(
                self.path, origin(key) if key is not None else f"contacts[{i}].{e.name}", str(e)
            ) from None

    def _set_contacts(self, structure, params, origin):
        """Apply params <contact>.<field> and all.<field> to a generated structure (file and
        inline contacts took theirs when built)."""
        if self.kind != "example":
            return structure
        try:
            changes = contact_changes(structure.contact_names, params, structure.contact_fields)
        except ParameterError as e:
            raise StudyError(self.path, origin(e.name), str(e)) from None
        for j, fields in enumerate(changes.values()):
            if fields:
                try:
                    structure = structure.with_contact(j, **{p: params[key] for p, key in fields.items()})
                except (ParameterError, ParameterTypeError) as e:
                    where = origin(fields[e.name]) if e.name in fields else "contacts"
                    raise StudyError(self.path, where, str(e)) from None
        return structure

    # -- rows ----------------------------------------------------------------------------------

    def paper_columns(self, structure, params):
        """Values of the paper's parameter columns (m ... kd1, schema.PARAM_COLUMNS) for a line:
        see the module docstring for what each holds for a structure."""
        out = {}
        args = self._args(params)
        for name in PAPER_ARGS:
            v = args.get(name)
            out[name] = float(v) if _arrow_type(v) == pa.float64() else None
        # the Jenkins contacts' (a gap has no kd, mu_n0, mu_gamma)
        jenkins = [c for c in structure.contacts if isinstance(c, Contact)]
        table = np.array([[getattr(c, p) for p in CONTACT_FIELDS] for c in jenkins])
        for j, p in enumerate(CONTACT_FIELDS):
            shared = len(table) and np.all(table[:, j] == table[0, j])
            out[p] = float(table[0, j]) if shared else None
        return out

    def extra_columns(self, structure, params, result):
        """The layout's columns for one result row (None where this structure lacks a DOF or
        contact of the layout, or the solver gave no per-DOF values)."""
        row = {FORCE_SCALE: float(params.get(FORCE_SCALE, 1.0))}
        args = self._args(params)
        for name, kind in self.layout.args:
            v = args.get(name)
            row[name] = None if v is None else (float(v) if kind == pa.float64() else v)
        contacts = {c.name: c for c in structure.contacts}
        changes = self._changes(params) if self.contacts else {}
        for name, spec, _ in self.contacts:
            if spec.get("law") == "contact2d":  # its fields are the element's, not its rows'
                contacts[name] = _contact2d_of(name, spec, params, changes[name])
        per_contact = {c: j for j, c in enumerate(structure.contact_names)}
        for name, spec, _ in self.contacts:
            if spec.get("law") == "iwan":
                element = _iwan_of(name, spec, params, changes[name])
                for p in IWAN_FIELDS:
                    row[f"{p}_{name}"] = float(getattr(element, p))
                sliders = [per_contact[c] for c in element.slider_names()]
                row[f"e_friction_{name}"] = (
                    None
                    if result.e_frictions is None
                    else float(np.sum(np.asarray(result.e_frictions)[sliders]))
                )
        for c in self.layout.pairs:
            normal = per_contact.get(f"{c}_n")
            closed = _item(result.stick_fractions, normal)
            row[f"{SEPARATED}_{c}"] = None if closed is None else 1.0 - closed
            # the normal row's force is N - n0: N's mean is n0 more, its first harmonic the same
            mean, amp = _item(result.force_means, normal), _item(result.force_amps_h1, normal)
            row[f"{NORMAL_FORCE[0]}_{c}"] = None if mean is None else contacts[c].n0 + mean
            row[f"{NORMAL_FORCE[1]}_{c}"] = amp
        per_dof = {d: i for i, d in enumerate(structure.dof_names)}
        for c in self.layout.contacts:
            j = per_contact.get(c)
            for p in self.layout.contact_fields(c):
                row[f"{p}_{c}"] = getattr(contacts[c], p) if c in contacts else None
            row[f"e_friction_{c}"] = _item(result.e_frictions, j)
            row[f"stick_fraction_{c}"] = _item(result.stick_fractions, j)
        for d in self.layout.named_dofs:
            i = per_dof.get(d)
            row[f"amp_{d}"] = _item(result.amps, i)  # amp_tuner for the DOF tuner
            row[f"offset_{d}"] = _item(result.offsets, i)
        for name, values in zip(DOF_LISTS, (result.amps, result.offsets)):
            row[name] = None if values is None else [_item(values, per_dof.get(d)) for d in self.layout.dofs]
        worst = None if result.amps is None else int(np.argmax(result.amps))
        row[AMP_MAX] = _item(result.amps, worst)
        row[AMP_MAX + "_dof"] = None if worst is None else structure.dof_names[worst]
        # the paper's amp_tuner, offset_tuner: the DOF named tuner, null where there is none
        row.setdefault("amp_tuner", None)
        row.setdefault("offset_tuner", None)
        return row

    def fingerprint(self):
        """What decides the structure, JSON-ready: the data file's name and sha256 (its content),
        or the inline matrices, or the generator and its fixed arguments; the contacts, the DOF
        names and the response. (The study text holds these too, but not the file's content.)"""
        inline = None
        if self.kind == "matrices":
            inline = {k: (np.real(v).tolist(), np.imag(v).tolist()) for k, v in self.arrays.items()}
        return {
            "kind": self.kind,
            "data_file": self.data_file,
            "sha256": self.data_hash,
            "matrices": inline,
            "example": self.example,
            "args": {
                k: list(v) if isinstance(v, tuple) else v for k, v in sorted((self.fixed_args or {}).items())
            },
            "contacts": [
                [name, {k: np.asarray(v).tolist() for k, v in sorted(spec.items())}]
                for name, spec, _ in self.contacts
            ],
            "dof_names": list(self.dof_names) if self.dof_names else None,
            "response": self.response,
        }


def _to_check(key, values):
    """The values of an axis to build structures with: a contact parameter or the force scale
    is checked value by value, so its extremes decide; a generator argument may change the DOFs
    and contacts (n_sectors), so all of its values are built."""
    if (key == FORCE_SCALE or "." in key) and len(values) > 2:
        # a list axis is a tuple; a range axis is increasing (and may be too long to scan)
        return (min(values), max(values)) if isinstance(values, tuple) else (values[0], values[-1])
    return values


def _item(values, i):
    return None if values is None or i is None else float(values[i])


def _origin(overrides, i):
    return lambda key: f"cases[{i}].{key}" if key in overrides else f"params.{key}"


def _arrow_type(v):
    if isinstance(v, bool):
        return pa.bool_()
    if isinstance(v, (int, float, np.integer, np.floating)):
        return pa.float64()
    if isinstance(v, str):
        return pa.string()
    return None  # lists, None: in the study text only


def _generator_params(example):
    return tuple(inspect.signature(EXAMPLES[example]).parameters)


def _int_if_whole(example, key, value):
    """Grid values are floats; a generator argument that takes an integer (its default is one,
    or it has none, as n_sectors) gets a whole value as int."""
    default = inspect.signature(EXAMPLES[example]).parameters[key].default
    wants_int = default is inspect.Parameter.empty or (is_integer(default))
    if wants_int and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


# -- the structure and contacts sections --------------------------------------------------------


def parse_source(doc, f) -> Source:
    """Validate the ``structure:`` and ``contacts:`` sections (file read here, once)."""
    spec = doc.get(STRUCTURE)
    if not isinstance(spec, dict):
        raise StudyError(
            f,
            STRUCTURE,
            "model structure needs a structure section: file, inline matrices (M, K, ...) or example",
        )
    kinds = [k for k in ("file", "M", "example") if k in spec]
    if len(kinds) != 1:
        raise StudyError(
            f,
            STRUCTURE,
            "give exactly one of file, inline matrices (M, K) or "
            "example" + ("" if kinds else " (K without M?)" if "K" in spec else ""),
        )
    if kinds == ["example"]:
        return _example_source(doc, spec, f)
    allowed = (("file", "names") if kinds == ["file"] else MATRIX_KEYS) + COMMON_KEYS
    for key in spec:
        if key not in allowed:
            raise StudyError(f, f"{STRUCTURE}.{key}", "unknown key" + _suggest(key, allowed))
    if kinds == ["file"]:
        arrays, raw, data_file, data_hash = _read_file(spec, f)
        kind = "file"
    else:
        arrays, raw, data_file, data_hash, kind = _inline(spec, f), None, None, None, "matrices"
    dof_names = spec.get("dof_names")
    if dof_names is not None:
        if not isinstance(dof_names, list) or not all(isinstance(s, str) for s in dof_names):
            raise StudyError(f, f"{STRUCTURE}.dof_names", "expected a list of names")
        dof_names = tuple(dof_names)
    n = np.shape(arrays["M"])[0] if np.ndim(arrays["M"]) == 2 else 1
    names = dof_names if dof_names is not None else tuple(f"q{i}" for i in range(n))
    response = _response(spec, names, raw, data_file, f)
    contacts = _contacts(doc.get("contacts"), names, f)
    return Source(
        str(f),
        kind,
        arrays=arrays,
        data_file=data_file,
        data_hash=data_hash,
        contacts=contacts,
        dof_names=dof_names,
        response=response,
    )


def _example_source(doc, spec, f):
    name = spec["example"]
    if name not in EXAMPLES:
        raise StudyError(
            f,
            f"{STRUCTURE}.example",
            f"unknown example {name!r}, expected one of "
            + ", ".join(EXAMPLES)
            + _suggest(name, list(EXAMPLES)),
        )
    gen = _generator_params(name)
    fixed = {}
    for key, value in spec.items():
        if key == "example":
            continue
        if key not in gen:
            raise StudyError(
                f, f"{STRUCTURE}.{key}", f"{name} takes no argument {key!r}" + _suggest(key, gen)
            )
        fixed[key] = tuple(value) if isinstance(value, list) else value
    if doc.get("contacts") is not None:
        raise StudyError(
            f,
            "contacts",
            f"{name} places its own contacts; set their parameters "
            "in params (<contact>.kd, .mu_n0, .mu_gamma, or all.<field>)",
        )
    return Source(str(f), "example", example=name, fixed_args=fixed)


def _fields_of(fields, spec, params, changes):
    """Each field's value: from the params key that sets it (changes, Source._changes), else
    the study's entry (None where neither gives it)."""
    return {p: params[changes[p]] if p in changes else spec.get(p) for p in fields}


def _iwan_of(name, spec, params, changes):
    """The tfd.Iwan of the iwan contact ``name`` (its study entry ``spec``) at these params: each
    field as _fields_of, else Iwan's default."""
    values = _fields_of(IWAN_FIELDS, spec, params, changes)
    values = {p: v for p, v in values.items() if v is not None}
    if isinstance(values.get("sliders"), float) and values["sliders"].is_integer():
        values["sliders"] = int(values["sliders"])  # grid values are floats
    return Iwan(**values, **{p: spec[p] for p in WHERE_KEYS if p in spec}, name=name)


def _gap_of(name, spec, params, changes):
    """The tfd.Gap of the gap contact ``name`` at these params (as _iwan_of)."""
    values = _fields_of(GAP_FIELDS, spec, params, changes)
    flags = {p: spec[p] for p in LAW_FLAGS["gap"] if p in spec}
    return Gap(**values, **flags, **{p: spec[p] for p in WHERE_KEYS if p in spec}, name=name)


def _contact2d_of(name, spec, params, changes):
    """The tfd.Contact2D of the contact2d contact ``name`` at these params (as _iwan_of)."""
    values = _fields_of(CONTACT2D_FIELDS, spec, params, changes)
    where = {p: spec[p] for p in LAW_WHERE["contact2d"] if p in spec}
    return Contact2D(**values, **where, name=name)


# the laws whose element a study builds itself (the Jenkins contact is built inline)
ELEMENTS = {"iwan": _iwan_of, "gap": _gap_of, "contact2d": _contact2d_of}


def _response(spec, names, raw, data_file, f):
    """structure.response: a DOF name or index, a list of weights (the response is their sum
    over the DOFs, as Structure's response=), or for a file the name of a vector it holds
    (NLvib's T_tip), which is read as that list (raw: the file's arrays, None inline)."""
    response = spec.get("response", 0)
    if isinstance(response, str) and response not in names and raw is not None:
        held = {k: v for k, v in raw.items() if np.size(v) == len(names)}
        if response not in held:
            raise StudyError(
                f,
                f"{STRUCTURE}.response",
                f"{response!r} is neither a DOF name ({', '.join(names)}) nor a vector of length "
                f"{len(names)} in {data_file} (it has {', '.join(held) or 'none'})",
            )
        if np.iscomplexobj(held[response]):
            raise StudyError(
                f, f"{STRUCTURE}.response", f"{response!r} in {data_file} is complex: weights are real"
            )
        return tuple(np.asarray(held[response], dtype=float).reshape(-1).tolist())
    weights = isinstance(response, list) and all(is_real(v) for v in response)
    if not (isinstance(response, str) or is_integer(response) or weights):
        raise StudyError(
            f,
            f"{STRUCTURE}.response",
            f"expected a DOF name or index, or a list of weights, got {response!r}",
        )
    return tuple(response) if weights else response


def _read_file(spec, f):
    where = f"{STRUCTURE}.file"
    if not isinstance(spec["file"], str):
        raise StudyError(f, where, f"expected a file name, got {spec['file']!r}")
    path = Path(spec["file"])
    path = path if path.is_absolute() else Path(f).parent / path
    names = spec.get("names")
    if names is not None and (
        not isinstance(names, dict)
        or set(names) - set(FILE_KEYS)
        or not all(isinstance(v, str) for v in names.values())
    ):
        raise StudyError(
            f,
            f"{STRUCTURE}.names",
            "expected a mapping of M, K, C, force to the names of the arrays in the file",
        )
    try:
        raw = file_arrays(path)
        arrays, _ = matrices_of(path, raw, names)
    except FileNotFoundError:
        raise StudyError(f, where, f"{path}: no such file or folder") from None
    except ParameterError as e:
        key = f"{STRUCTURE}.names.{e.name}" if names and e.name in names else where
        raise StudyError(f, key, str(e)) from None
    except (OSError, ValueError) as e:
        raise StudyError(f, where, f"{path}: cannot read it ({e})") from None
    h = hashlib.sha256()
    for p in sorted(path.glob("*.mtx")) if path.is_dir() else [path]:
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return arrays, raw, str(path), h.hexdigest()


def _inline(spec, f):
    if "K" not in spec:
        raise StudyError(f, f"{STRUCTURE}.K", "missing (inline matrices need M and K)")
    arrays = {}
    for key in ("M", "K", "C", "force", "force_im"):
        if key in spec:
            try:
                arrays[key] = np.array(spec[key], dtype=float)
            except (TypeError, ValueError):
                raise StudyError(
                    f, f"{STRUCTURE}.{key}", "expected numbers (a matrix, or a vector for force)"
                ) from None
    if "force_im" in arrays:
        if "force" not in arrays or arrays["force"].shape != arrays["force_im"].shape:
            raise StudyError(f, f"{STRUCTURE}.force_im", "needs force, of the same length")
        arrays["force"] = arrays["force"] + 1j * arrays.pop("force_im")
    return arrays


def _contacts(raw, dof_names, f):
    """(name, spec, where) per contact; DOF names in dof/dofs resolved to indices."""
    if raw is None or raw == []:
        return ()
    out = []
    for i, where, c, name in named_entries(f, "contacts", raw, "contact"):
        law = c.get("law", "jenkins")
        if law not in LAWS:
            raise StudyError(f, f"{where}.law", f"unknown law {law!r}; the laws are {', '.join(LAWS)}")
        allowed = ("name", "law", *LAWS[law], *LAW_FLAGS.get(law, ()), *LAW_WHERE.get(law, WHERE_KEYS))
        for key in c:
            if key not in allowed:
                raise StudyError(
                    f, f"{where}.{key}", f"unknown contact key (law {law})" + _suggest(key, allowed)
                )
        if not isinstance(name, str) or not NAME.match(name) or name == ALL_CONTACTS:
            raise StudyError(
                f,
                f"{where}.name",
                f"a contact name is an identifier (letters, "
                f"digits, _) other than {ALL_CONTACTS!r}, got {name!r}",
            )
        spec = {k: v for k, v in c.items() if k != "name"}  # "law" only where given
        for suffix in ("", "_t", "_n"):  # a contact2d's two directions end in _t and _n
            dof, dofs, w = f"dof{suffix}", f"dofs{suffix}", f"w{suffix}"
            if dof in spec:
                spec[dof] = _dof_index(spec[dof], dof_names, f, f"{where}.{dof}")
            if dofs in spec:
                d = spec[dofs]
                if not isinstance(d, list) or len(d) != 2:
                    raise StudyError(f, f"{where}.{dofs}", "expected two DOFs, [i, j] (u = q_i - q_j)")
                spec[dofs] = tuple(_dof_index(x, dof_names, f, f"{where}.{dofs}") for x in d)
            if w in spec:
                try:
                    spec[w] = np.array(spec[w], dtype=float)
                except (TypeError, ValueError):
                    raise StudyError(f, f"{where}.{w}", "expected a list of numbers") from None
        for p in LAWS[law]:
            if p in spec:
                spec[p] = (
                    axis(f, f"{where}.{p}", spec[p])[0]
                    if not isinstance(spec[p], (list, dict))
                    else _no_axis(f, f"{where}.{p}", name, p)
                )
        out.append((name, spec, where))
    return tuple(out)


def _no_axis(f, where, name, p):
    raise StudyError(f, where, f"a contact holds single values; make it an axis as params {name}.{p}")


def _dof_index(ref, dof_names, f, where):
    if isinstance(ref, str):
        if ref not in dof_names:
            raise StudyError(
                f,
                where,
                f"no DOF named {ref!r}; the DOFs are " + ", ".join(dof_names) + _suggest(ref, dof_names),
            )
        return dof_names.index(ref)
    if not is_integer(ref) or not 0 <= ref < len(dof_names):
        raise StudyError(f, where, f"expected a DOF name or an index in 0..{len(dof_names) - 1}, got {ref!r}")
    return ref
