"""Read and check a model's declarative variable table (``fmu_src/models/<Model>/variables.toml``).

The table is the single source of truth for an FMU's interface: value references, the C
defaults and both modelDescription.xml versions are all derived from it (by the build,
``fmu_build``, which imports this reader).  At run time the scenario checks and
``ism-cosim export`` read it from the copy every FMU of this project carries in
``sources/variables.toml`` (:func:`load_table`).
"""
from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

TYPES = ("Real", "Integer", "Boolean", "String")
CAUSALITIES = ("parameter", "input", "output")

#: SI decomposition of every unit the tables may use (FMI BaseUnit exponents).
UNITS = {
    "1": {},
    "m": {"m": 1},
    "s": {"s": 1},
    "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "Hz": {"s": -1},
    "m/s2": {"m": 1, "s": -2},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "1/rad": {"rad": -1},
}
#: unit of the time derivative of a state in the given unit
DERIVATIVE_UNITS = {"m": "m/s", "rad": "rad/s", "rad/s": "rad/s2", "1": "Hz", "m/s": "m/s2"}


@dataclass(frozen=True)
class Variable:
    name: str
    value_reference: int
    causality: str
    type: str
    description: str
    start: object = None
    unit: str | None = None
    min: float | None = None
    max: float | None = None
    depends: tuple[str, ...] | None = None
    #: a continuous state of the Model Exchange interface (a Real output; table key ``state``)
    state: bool = False
    #: for the generated derivative ``der(<state>)``: the name of its state
    derivative_of: str | None = None

    @property
    def variability(self) -> str:
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"

    @property
    def c_name(self) -> str:
        """Its field in the generated C ModelData (``der(x)`` is ``der_x``)."""
        return f"der_{self.derivative_of}" if self.derivative_of else self.name


@dataclass(frozen=True)
class Model:
    name: str
    description: str
    directory: Path
    sources: tuple[str, ...]
    step_size: float
    variables: tuple[Variable, ...]
    digest: str = field(default="")
    #: state name -> the inputs and states its derivative depends on (table key
    #: ``derivative_depends`` of the state)
    derivative_depends: dict = field(default_factory=dict)
    #: state name -> what its derivative is (table key ``derivative_description``; "eq. (1)"
    #: if absent)
    derivative_descriptions: dict = field(default_factory=dict)

    def by_name(self, name: str) -> Variable:
        for v in self.all_variables:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def states(self) -> tuple[Variable, ...]:
        """The continuous states: a model with states also has a Model Exchange interface."""
        return tuple(v for v in self.variables if v.state)

    @property
    def derivatives(self) -> tuple[Variable, ...]:
        """``der(<state>)`` for each state, generated (not in the table): local Real variables
        with the value references after the table's, so the table's own stay as they are."""
        first = len(self.variables) + 1
        return tuple(Variable(
            name=f"der({v.name})", value_reference=first + i, causality="local", type="Real",
            description=f"time derivative of {v.name}, {self.derivative_descriptions[v.name]}",
            unit=DERIVATIVE_UNITS[v.unit],
            depends=self.derivative_depends[v.name], derivative_of=v.name)
            for i, v in enumerate(self.states))

    @property
    def all_variables(self) -> tuple[Variable, ...]:
        """The table's variables, then the generated derivatives (value reference order)."""
        return self.variables + self.derivatives

    @property
    def instantiation_token(self) -> str:
        d = self.digest
        return f"{{{d[:8]}-{d[8:12]}-{d[12:16]}-{d[16:20]}-{d[20:32]}}}"


class TableError(ValueError):
    """A variable table that cannot produce a valid FMU."""


def _check(condition: bool, where: str, message: str) -> None:
    if not condition:
        raise TableError(f"{where}: {message}")


def load_model(directory: Path, extra_digest: bytes = b"") -> Model:
    """Parse and validate ``directory/variables.toml``; value references are 1, 2, ... in order.

    ``extra_digest`` (the C sources) enters the instantiation token, so a binary built from
    other sources refuses a stale modelDescription.xml.
    """
    path = directory / "variables.toml"
    raw = path.read_bytes()
    table = tomllib.loads(raw.decode())
    meta = table.get("model", {})
    name = meta.get("name", directory.name)
    _check(name == directory.name, str(path), f"model name {name!r} differs from its folder")
    variables = []
    derivative_depends: dict[str, tuple[str, ...]] = {}
    derivative_descriptions: dict[str, str] = {}
    seen = set()
    for index, entry in enumerate(table.get("variable", []), start=1):
        where = f"{path} variable #{index}"
        vname = entry.get("name")
        _check(isinstance(vname, str) and vname.isidentifier(), where, f"bad name {vname!r}")
        _check(vname not in seen and vname != "time", where, f"duplicate or reserved name {vname!r}")
        seen.add(vname)
        causality = entry.get("causality")
        _check(causality in CAUSALITIES, where, f"causality must be one of {CAUSALITIES}")
        vtype = entry.get("type")
        _check(vtype in TYPES, where, f"type must be one of {TYPES}")
        unit = entry.get("unit")
        _check(unit is None or unit in UNITS, where, f"unknown unit {unit!r}; add it to UNITS")
        start = entry.get("start")
        if causality in ("parameter", "input"):
            _check(start is not None, where, "parameters and inputs need a start value")
        else:
            _check(start is None, where, "outputs are calculated and take no start value")
            _check("depends" in entry, where, "outputs must list their input dependencies")
        if vtype == "Real" and start is not None:
            _check(isinstance(start, (int, float)) and math.isfinite(start), where, "bad start")
        if vtype == "String" and start is not None:
            _check(isinstance(start, str) and "\0" not in start, where, "bad string start")
        lo, hi = entry.get("min"), entry.get("max")
        if causality in ("parameter", "input") and vtype in ("Real", "Integer"):
            # Importers see the range in modelDescription.xml and the FMU refuses values outside
            # it; an unbounded parameter or input is how huge finite values reached the laws.
            _check(lo is not None and hi is not None, where,
                   "parameters and inputs of type Real or Integer need a declared min and max")
        if start is not None and vtype in ("Real", "Integer"):
            _check(lo is None or start >= lo, where, "start below min")
            _check(hi is None or start <= hi, where, "start above max")
        depends = entry.get("depends")
        state = entry.get("state", False)
        _check(isinstance(state, bool), where, "state must be true or false")
        if state:
            _check(causality == "output" and vtype == "Real", where, "a state must be a Real output")
            _check(unit in DERIVATIVE_UNITS, where, f"a state needs a unit of {sorted(DERIVATIVE_UNITS)}")
            _check(isinstance(entry.get("derivative_depends"), list), where,
                   "a state must list what its derivative depends on (derivative_depends)")
            derivative_depends[vname] = tuple(entry["derivative_depends"])
            derivative_descriptions[vname] = entry.get("derivative_description", "eq. (1)")
        else:
            _check("derivative_depends" not in entry, where, "derivative_depends without state")
        variables.append(Variable(
            name=vname, value_reference=index, causality=causality, type=vtype,
            description=entry.get("description", ""), start=start, unit=unit,
            min=lo, max=hi, depends=tuple(depends) if depends is not None else None, state=state))
    inputs = {v.name for v in variables if v.causality == "input"}
    states = {v.name for v in variables if v.state}
    for v in variables:
        for dep in v.depends or ():
            # A state is a known of the Model Exchange interface (FMI 2.0 and 3.0, ModelStructure).
            _check(dep in inputs or dep in states, f"{path} {v.name}",
                   f"dependency {dep!r} is neither an input nor a state")
    for state_name, deps in derivative_depends.items():
        for dep in deps:
            _check(dep in inputs or dep in states, f"{path} {state_name}",
                   f"derivative dependency {dep!r} is neither an input nor a state")
    digest = hashlib.sha256(raw + extra_digest).hexdigest()
    return Model(name=name, description=meta.get("description", ""), directory=directory,
                 sources=tuple(meta.get("sources", ())), step_size=float(meta.get("step_size", 1e-3)),
                 variables=tuple(variables), digest=digest, derivative_depends=derivative_depends,
                 derivative_descriptions=derivative_descriptions)


def load_table(model: str | Path) -> Model:
    """The variable table (the source of the modelDescription.xml) of an FMU built by this
    project, read from the copy it carries in ``sources/variables.toml``, or of a model name,
    read from the checkout's fmu_src/models/ (:data:`cosim.engine.locate.CHECKOUT_MODELS`)."""
    if Path(model).suffix != ".fmu":
        from .locate import CHECKOUT_MODELS

        return load_model(CHECKOUT_MODELS / str(model))
    import tempfile
    import zipfile

    with zipfile.ZipFile(model) as z, tempfile.TemporaryDirectory() as tmp:
        try:
            text = z.read("sources/variables.toml")
        except KeyError:
            raise ValueError(f"{model} carries no sources/variables.toml: it was not built by this "
                             "project's build_fmu.py, or by an older one; rebuild it") from None
        folder = Path(tmp) / Path(model).stem  # load_model checks the folder names the model
        folder.mkdir()
        (folder / "variables.toml").write_bytes(text)
        return load_model(folder)
