"""The sweep file (docs/harness.md, Sweeps): validation and expansion into cells.

A sweep names base scenarios, policies, seeds and parameter axes; the axes' values
make scenario variants (their product, or one axis at a time around nominal), and
each (variant, policy, seed) is one cell, one episode of the harness.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hopper_env import strict_json
from hopper_env.bench.errors import HarnessError
from hopper_env.bench.seeds import TooManySeeds, parse_seeds

FORMAT = "hopper_env.sweep/1"

#: Keys of the sweep file's top level; the grid keys among them are defaults for
#: every entry of ``grids``.
TOP_KEYS = ("format", "name", "description", "model_knows_plant", "bootstrap_seed", "grids")
GRID_KEYS = ("name", "scenarios", "policies", "extra_policies", "seeds", "axes", "mode")
AXIS_KEYS = ("path", "values", "range", "scale", "of")
RANGE_KEYS = ("start", "stop", "num")
MODES = ("product", "one_at_a_time")
#: Override sections an axis path may start with (docs/model.md, Parameters), and
#: ``noise`` (docs/environment.md, Scenarios).
OVERRIDE_SECTIONS = ("plant", "control", "integrator")
NOISE_KEYS = ("height", "speed", "angle", "rate", "length", "time", "action")
#: Bound on the cells of one sweep, against a typo like num = 1e6 filling a disk.
MAX_CELLS = 1_000_000
RANGE_NUM_MAX = 10_000


#: An axis value: a number, or for a switch or an option (``control.placement``,
#: ``control.hip_torque_enabled``) a string or a bool.
Value = float | int | bool | str
#: A point of a curve: (grid name, base scenario, axis path, value, variant name).
Point = tuple[str, str, str, Value, str]


def value_text(value: Value) -> str:
    """An axis value as written in names and tables: numbers to 6 significant digits."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    return f"{value:.6g}"


@dataclasses.dataclass(frozen=True)
class Axis:
    path: str
    values: tuple[Value, ...]
    #: Values are factors of the base scenario's value (of ``of`` for ``noise``).
    scale: bool = False
    of: Mapping[str, float] | None = None

    def label(self, value: Value) -> str:
        return f"{self.path}={'x' if self.scale else ''}{value_text(value)}"

    @property
    def numeric(self) -> bool:
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.values)


@dataclasses.dataclass(frozen=True)
class Variant:
    """One scenario of the grid: a base scenario with axis values applied."""

    name: str
    base: str
    #: Axis path -> value (as written in the sweep: a factor for a scaled axis).
    coords: Mapping[str, Value]
    scenario: Mapping[str, Any]
    scenario_hash: str


@dataclasses.dataclass(frozen=True)
class Cell:
    variant: Variant
    policy: str
    seed: int

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.variant.name, self.policy, self.seed)

    def label(self) -> str:
        return f"{self.variant.name} / {self.policy} / seed {self.seed}"


@dataclasses.dataclass(frozen=True)
class Grid:
    name: str
    scenarios: tuple[str, ...]
    policies: tuple[str, ...]
    seeds: tuple[int, ...]
    axes: tuple[Axis, ...]
    mode: str


@dataclasses.dataclass(frozen=True)
class Sweep:
    name: str
    description: str
    model_knows_plant: bool
    bootstrap_seed: int
    grids: tuple[Grid, ...]
    #: The cells in canonical order: grid, base scenario, variant, policy, seed.
    cells: tuple[Cell, ...]
    #: The curves' points: each value of a one-at-a-time axis (or of the one axis of a
    #: product grid) with the variant that holds it; the nominal value is the base.
    points: tuple[Point, ...]
    #: Hash of the normalised sweep (its document), to match a resumed output.
    digest: str
    #: Each grid's name and the keys of its cells, those it shares with an earlier
    #: grid (run once, there) included: the summary's rows are per grid.
    grid_cells: tuple[tuple[str, tuple[tuple[str, str, int], ...]], ...] = ()

    def document(self) -> dict[str, Any]:
        """The normalised sweep: every default filled in, ranges expanded."""
        return {
            "format": FORMAT,
            "name": self.name,
            "description": self.description,
            "model_knows_plant": self.model_knows_plant,
            "bootstrap_seed": self.bootstrap_seed,
            "grids": [
                {
                    "name": g.name,
                    "scenarios": list(g.scenarios),
                    "policies": list(g.policies),
                    "seeds": list(g.seeds),
                    "mode": g.mode,
                    "axes": [
                        {"path": a.path, "values": list(a.values), "scale": a.scale}
                        | ({"of": dict(a.of)} if a.of is not None else {})
                        for a in g.axes
                    ],
                }
                for g in self.grids
            ],
        }

    def variants(self) -> list[Variant]:
        """Each variant once, in cell order."""
        return list({c.variant.name: c.variant for c in self.cells}.values())


def _at(where: str, sub: str) -> str:
    return f"{where}.{sub}" if where else sub


def _fail(where: str, msg: str) -> HarnessError:
    """An error at a key of the sweep (`where`, e.g. ``grids[0].axes[1].range.num``)."""
    return HarnessError(f"{where} {msg}" if where else msg)


def _check_keys(obj: Any, known: Sequence[str], where: str) -> dict[str, Any]:
    if not isinstance(obj, dict):
        raise _fail(where, f"must be an object, got {type(obj).__name__}")
    for k in obj:
        if k not in known:
            raise HarnessError((f"{where}: " if where else "") + f"unknown key '{k}'; known: {', '.join(known)}")
    return obj


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _fail(where, f"must be a finite number, got {json.dumps(v)}")
    return float(v)


def _value(v: Any, where: str, scale: bool) -> Value:
    """An axis value: a finite number (an integer stays one, for integer parameters), or
    unscaled a bool or a non-empty string."""
    if not scale and (isinstance(v, bool) or (isinstance(v, str) and v)):
        return v
    if not scale and isinstance(v, int):
        return v
    if scale and (isinstance(v, bool) or not isinstance(v, (int, float))):
        raise _fail(where, f"must be a finite number (a scale factor), got {json.dumps(v)}")
    if isinstance(v, str) or v is None or isinstance(v, (list, dict)):
        raise _fail(where, f"must be a finite number, a bool or a string, got {json.dumps(v)}")
    return _number(v, where)


def _int(v: Any, where: str, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise _fail(where, f"must be an integer in [{lo}, {hi}], got {json.dumps(v)}")
    return v


def _names(v: Any, where: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not v:
        raise _fail(where, f"must be a non-empty list of names, got {json.dumps(v)}")
    for i, s in enumerate(v):
        if not isinstance(s, str) or not s:
            raise _fail(f"{where}[{i}]", f"must be a non-empty string, got {json.dumps(s)}")
    if len(set(v)) != len(v):
        raise _fail(where, "lists a name twice")
    return tuple(v)


def _seeds(v: Any, where: str) -> tuple[int, ...]:
    if isinstance(v, str):
        try:
            return tuple(parse_seeds(v, limit=MAX_CELLS))
        except TooManySeeds as e:
            raise _fail(where, f"has {e.count} seeds; a sweep has at most {MAX_CELLS} cells") from None
        except ValueError:
            raise _fail(where, f"must be like 0,1,2 or 0-9, got '{v}'") from None
    if not isinstance(v, list) or not v:
        raise _fail(where, f"must be a non-empty list of seeds or a string like '0-9', got {json.dumps(v)}")
    seeds = tuple(_int(s, f"{where}[{i}]", 0, 2**63 - 1) for i, s in enumerate(v))
    if len(set(seeds)) != len(seeds):
        raise _fail(where, "lists a seed twice")
    return seeds


def _axis(obj: Any, where: str) -> Axis:
    a = _check_keys(obj, AXIS_KEYS, where)
    path = a.get("path")
    if not isinstance(path, str):
        raise _fail(_at(where, "path"), f"must be a string like 'plant.m_s' or 'noise', got {json.dumps(path)}")
    section, _, key = path.partition(".")
    scale = a.get("scale", False)
    if not isinstance(scale, bool):
        raise _fail(_at(where, "scale"), f"must be true or false, got {json.dumps(scale)}")
    if section in OVERRIDE_SECTIONS and key and "." not in key:
        pass
    elif section == "noise" and (key in NOISE_KEYS or (not key and scale)):
        pass
    elif path == "noise":
        raise _fail(_at(where, "path"), "'noise' (every level at once) needs \"scale\": true")
    else:
        raise _fail(
            _at(where, "path"),
            f"'{path}' is not an override path; use {', '.join(s + '.KEY' for s in OVERRIDE_SECTIONS)}, "
            f"noise.KEY ({', '.join(NOISE_KEYS)}) or noise (with scale)",
        )
    of = a.get("of")
    if of is not None:
        if path != "noise":
            raise _fail(_at(where, "of"), "only the 'noise' axis takes 'of' (the noise levels its factors scale)")
        _check_keys(of, NOISE_KEYS, _at(where, "of"))
        of = {k: _number(v, _at(where, f"of.{k}")) for k, v in of.items()}
        for k, v in of.items():
            if v < 0:
                raise _fail(_at(where, f"of.{k}"), f"must be >= 0, got {v}")
    if ("values" in a) == ("range" in a):
        raise _fail(where, "needs exactly one of 'values' (a list) and 'range' ({start, stop, num})")
    if "values" in a:
        vals = a["values"]
        if not isinstance(vals, list) or not vals:
            raise _fail(_at(where, "values"), f"must be a non-empty list of values, got {json.dumps(vals)}")
        values: tuple[Value, ...] = tuple(_value(v, _at(where, f"values[{i}]"), scale) for i, v in enumerate(vals))
    else:
        r = _check_keys(a["range"], RANGE_KEYS, _at(where, "range"))
        for k in RANGE_KEYS:
            if k not in r:
                raise _fail(_at(where, "range"), f"missing key '{k}' (needs start, stop, num)")
        start, stop = _number(r["start"], _at(where, "range.start")), _number(r["stop"], _at(where, "range.stop"))
        num = _int(r["num"], _at(where, "range.num"), 1, RANGE_NUM_MAX)
        if num == 1 and start != stop:
            raise _fail(_at(where, "range"), f"num = 1 needs start = stop, got {start} and {stop}")
        values = _linspace(start, stop, num)
    if len({(type(v) is bool, v) for v in values}) != len(values):
        raise _fail(_at(where, "values"), "lists a value twice")
    if len({Axis(path, (v,), scale).label(v) for v in values}) != len(values):
        raise _fail(
            _at(where, "values"), "has values equal to 6 significant digits (their variants' names would clash)"
        )
    if scale and any(float(v) < 0 for v in values):
        raise _fail(_at(where, "values"), "scale factors must be >= 0")
    return Axis(path, values, scale, of)


def _linspace(start: float, stop: float, num: int) -> tuple[float, ...]:
    """`num` evenly spaced values from `start` to `stop`, both included; each computed
    from the ends alone (no accumulated sum), so the same on every machine."""
    if num == 1:
        return (start,)
    return tuple(start + (stop - start) * i / (num - 1) if i < num - 1 else stop for i in range(num))


def _grid(obj: Any, defaults: Mapping[str, Any], where: str, index: int) -> Grid:
    inherited = {k: v for k, v in defaults.items() if k in GRID_KEYS and k not in ("name", "extra_policies")}
    g = {**inherited, **_check_keys(obj, GRID_KEYS, where)}
    for k in ("scenarios", "policies"):
        if k not in g:
            raise _fail(where, f"missing key '{k}' (here or at the top level)")
    name = g.get("name", f"grid{index}")
    if not isinstance(name, str) or not name:
        raise _fail(_at(where, "name"), f"must be a non-empty string, got {json.dumps(name)}")
    mode = g.get("mode", "product")
    if mode not in MODES:
        raise _fail(_at(where, "mode"), f"must be one of {', '.join(MODES)}, got {json.dumps(mode)}")
    axes_obj = g.get("axes", [])
    if not isinstance(axes_obj, list):
        raise _fail(_at(where, "axes"), f"must be a list of axes, got {json.dumps(axes_obj)}")
    axes = tuple(_axis(a, _at(where, f"axes[{i}]")) for i, a in enumerate(axes_obj))
    if len({a.path for a in axes}) != len(axes):
        raise _fail(_at(where, "axes"), "lists a path twice")
    policies = _names(g["policies"], _at(where, "policies"))
    if "extra_policies" in g:
        policies = _names(
            [*policies, *_names(g["extra_policies"], _at(where, "extra_policies"))], _at(where, "policies")
        )
    return Grid(
        name,
        _names(g["scenarios"], _at(where, "scenarios")),
        policies,
        _seeds(g.get("seeds", [0]), _at(where, "seeds")),
        axes,
        mode,
    )


def parse(doc: Any, where: str = "") -> Sweep:
    """A validated sweep from its parsed JSON; a HarnessError names the first bad key."""
    top = _check_keys(doc, (*TOP_KEYS, *GRID_KEYS), where)
    fmt = top.get("format", FORMAT)
    if fmt != FORMAT:
        raise _fail(_at(where, "format"), f"must be '{FORMAT}', got {json.dumps(fmt)}")
    name = top.get("name", "sweep")
    desc = top.get("description", "")
    if not isinstance(name, str) or not name:
        raise _fail(_at(where, "name"), f"must be a non-empty string, got {json.dumps(name)}")
    if not isinstance(desc, str):
        raise _fail(_at(where, "description"), f"must be a string, got {json.dumps(desc)}")
    mkp = top.get("model_knows_plant", False)
    if not isinstance(mkp, bool):
        raise _fail(_at(where, "model_knows_plant"), f"must be true or false, got {json.dumps(mkp)}")
    boot = _int(top.get("bootstrap_seed", 0), _at(where, "bootstrap_seed"), 0, 2**32 - 1)
    if "grids" in top:
        grids_obj = top["grids"]
        if not isinstance(grids_obj, list) or not grids_obj:
            raise _fail(_at(where, "grids"), f"must be a non-empty list of grids, got {json.dumps(grids_obj)}")
        grids = tuple(_grid(g, top, _at(where, f"grids[{i}]"), i) for i, g in enumerate(grids_obj))
    else:
        grids = (_grid({k: v for k, v in top.items() if k in GRID_KEYS}, {}, where, 0),)
    if len({g.name for g in grids}) != len(grids):
        raise _fail(_at(where, "grids"), "two grids have the same name")
    # Counted from the lists' lengths before any variant is built (an upper bound: a
    # one-at-a-time axis's nominal value and cells shared by grids are run once).
    bound = sum(_variant_count(g) * len(g.scenarios) * len(g.policies) * len(g.seeds) for g in grids)
    if bound > MAX_CELLS:
        raise _fail(where, f"has up to {bound} cells; at most {MAX_CELLS}")
    cells, points, grid_cells = _expand(grids)
    if len(cells) > MAX_CELLS:
        raise _fail(where, f"has {len(cells)} cells; at most {MAX_CELLS}")
    sweep = Sweep(name, desc, mkp, boot, grids, tuple(cells), tuple(points), "", grid_cells)
    digest = hashlib.sha256(json.dumps(sweep.document(), sort_keys=True).encode()).hexdigest()[:16]
    return dataclasses.replace(sweep, digest=digest)


def _variant_count(g: Grid) -> int:
    """The variants of each base scenario of `g`, at most: their product, or the base
    and each value of each axis (docs/harness.md, Sweeps)."""
    if g.mode == "product":
        return math.prod(len(a.values) for a in g.axes)
    return 1 + sum(len(a.values) for a in g.axes)


def load(path: str | Path) -> Sweep:
    """The sweep file at `path`, validated (hopper_env.strict_json: NaN, duplicate keys,
    out-of-range numbers and deep nesting refused)."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise HarnessError(f"sweep file {path}: {e.strerror or e}") from None
    try:
        doc = strict_json.loads(text)
    except ValueError as e:
        raise HarnessError(f"sweep file {path}: not valid JSON: {e}") from None
    try:
        return parse(doc)
    except HarnessError as e:
        raise HarnessError(f"sweep file {path}: {e}") from None


# --- Expansion ------------------------------------------------------------------


def _base_values(scenario: Mapping[str, Any]) -> dict[str, Any]:
    """The base scenario's effective configuration (its overrides over the defaults of
    docs/model.md, Parameters), by section."""
    from hopper_env import _core

    text = json.dumps(scenario)
    env = _core.Env3d(text) if scenario.get("model") == "3d" else _core.Env(text)
    cfg: dict[str, Any] = json.loads(env.config_json())
    return cfg


def _apply(scenario: dict[str, Any], axis: Axis, value: Value, nominal: Mapping[str, Any], where: str) -> None:
    section, _, key = axis.path.partition(".")
    if section == "noise":
        noise = dict(scenario.get("noise") or {})
        if not key:
            levels = axis.of if axis.of is not None else (scenario.get("noise") or {})
            if not levels:
                raise _fail(
                    where, f"axis 'noise' scales the scenario's noise, and '{scenario['name']}' has none; give 'of'"
                )
            noise.update({k: float(v) * float(value) for k, v in levels.items()})
        elif axis.scale:
            noise[key] = float((scenario.get("noise") or {}).get(key, 0.0)) * float(value)
        else:
            noise[key] = value
        scenario["noise"] = noise
        return
    base = nominal.get(section, {})
    if key not in base:
        raise _fail(where, f"'{axis.path}': unknown {section} parameter; known: {', '.join(sorted(base))}")
    if axis.scale:
        if isinstance(base[key], bool) or not isinstance(base[key], (int, float)):
            raise _fail(where, f"'{axis.path}' is not a number and cannot be scaled")
        v: Any = float(base[key]) * float(value)
    else:
        v = value
    overrides = scenario.setdefault("overrides", {})
    overrides[section] = {**overrides.get(section, {}), key: v}


def _is_nominal(axis: Axis, value: Value, base: Mapping[str, Any], nominal: Mapping[str, Any], where: str) -> bool:
    """Whether `value` leaves the base scenario as it is, in effect (the nominal point
    of a one-at-a-time axis): same configuration, same non-zero noise levels."""
    sc = copy.deepcopy(dict(base))
    _apply(sc, axis, value, nominal, where)

    def levels(s: Mapping[str, Any]) -> dict[str, float]:
        return {k: float(v) for k, v in (s.get("noise") or {}).items() if v != 0}

    return levels(sc) == levels(base) and _base_values(sc) == nominal


def _variant(base: Mapping[str, Any], coords: Sequence[tuple[Axis, Value]], nominal: Any, where: str) -> Variant:
    from hopper_env.bench.provenance import scenario_hash
    from hopper_env.scenarios import scenario_json

    sc = copy.deepcopy(dict(base))
    for axis, value in coords:
        _apply(sc, axis, value, nominal, where)
    name = "+".join([str(base["name"])] + [a.label(v) for a, v in coords])
    sc["name"] = name
    try:
        text = scenario_json(sc)
    except (ValueError, TypeError) as e:
        raise _fail(where, f"variant {name}: {e}") from None
    return Variant(name, str(base["name"]), {a.path: v for a, v in coords}, json.loads(text), scenario_hash(text))


def _expand(
    grids: Sequence[Grid],
) -> tuple[list[Cell], list[Point], tuple[tuple[str, tuple[tuple[str, str, int], ...]], ...]]:
    from hopper_env.scenarios import resolve_scenario

    cells: list[Cell] = []
    points: list[Point] = []
    seen: dict[tuple[str, str, int], str] = {}
    per_grid: list[tuple[str, tuple[tuple[str, str, int], ...]]] = []
    named: dict[str, tuple[str, str]] = {}  # base name -> (spec, scenario text)
    for gi, g in enumerate(grids):
        where = f"grids[{gi}]"
        keys: list[tuple[str, str, int]] = []
        for spec in g.scenarios:
            _, text = resolve_scenario(spec)
            base = json.loads(text)
            # Cells are found by variant name, so two scenarios with one name would be merged.
            first = named.setdefault(str(base["name"]), (spec, text))
            if first[1] != text:
                raise _fail(
                    _at(where, "scenarios"),
                    f"'{first[0]}' and '{spec}' are different scenarios both named '{base['name']}'; rename one",
                )
            nominal = _base_values(base)
            variants: list[Variant] = []
            if g.mode == "product":
                for combo in itertools.product(*[[(a, v) for v in a.values] for a in g.axes]):
                    variants.append(_variant(base, combo, nominal, where))
                if len(g.axes) == 1:
                    points += [
                        (g.name, str(base["name"]), g.axes[0].path, v, var.name)
                        for v, var in zip(g.axes[0].values, variants)
                    ]
            else:
                variants.append(_variant(base, (), nominal, where))
                for a in g.axes:
                    for v in a.values:
                        if _is_nominal(a, v, base, nominal, where):
                            points.append((g.name, str(base["name"]), a.path, v, variants[0].name))
                        else:
                            variants.append(_variant(base, ((a, v),), nominal, where))
                            points.append((g.name, str(base["name"]), a.path, v, variants[-1].name))
            for var in variants:
                for pol in g.policies:
                    for seed in g.seeds:
                        cell = Cell(var, pol, seed)
                        keys.append(cell.key)
                        if cell.key in seen:
                            # The same cell from two grids is run once, where it first appears.
                            continue
                        seen[cell.key] = g.name
                        cells.append(cell)
        per_grid.append((g.name, tuple(dict.fromkeys(keys))))
    return cells, points, tuple(per_grid)
