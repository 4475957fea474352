"""Reading design files: TOML in, a validated frozen :class:`Design` out.

Every refusal is a :class:`~pidob_design.errors.DesignError` that names the dotted key path,
the value, and the file and line where they can be found.
"""

from __future__ import annotations

import copy
import hashlib
import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pidob_design.design.expression import ExpressionError, parse_expression
from pidob_design.design.laws import scaled_gains
from pidob_design.design.schema import (
    AXES,
    CONFIGURATIONS,
    CONTROL_LAWS,
    DISTURBANCE_MODELS,
    KINEMATICS,
    SCALING_LAWS,
    SWITCHING_VARIANTS,
    TERM_KINDS,
    Controller,
    Design,
    DesignSource,
    Disturbance,
    DisturbanceTerm,
    Mismatch,
    MonteCarlo,
    Noise,
    Observer,
    ObserverScaling,
    Requirements,
    RotorData,
    Simulation,
    Vehicle,
)
from pidob_design.design.tables import (
    TableReader,
    describe_value,
    locate_error,
    read_toml,
)
from pidob_design.errors import DesignError

__all__ = ["apply_override", "available_presets", "design_from_dict", "load_design"]

_PRESETS = "pidob_design.design.presets"


def available_presets() -> tuple[str, ...]:
    """Names of the bundled presets, for example ``("paper",)``."""
    folder = resources.files(_PRESETS)
    return tuple(sorted(item.name[:-5] for item in folder.iterdir() if item.name.endswith(".toml")))


def _vehicle(table: TableReader) -> Vehicle:
    rotor = None
    if table.has("rotor"):
        data = table.table("rotor")
        rotor = RotorData(
            thrust_coefficient=data.number("thrust_coefficient", required=True, positive=True),
            torque_coefficient=data.number("torque_coefficient", required=True, positive=True),
            radius=data.number("radius", required=True, positive=True),
            air_density=data.number("air_density", 1.225, positive=True),
            speed_min=data.number("speed_min", 0.0, nonnegative=True),
            speed_max=data.number("speed_max", None, positive=True),
            motor_time_constant=data.number("motor_time_constant", 0.0, nonnegative=True),
        )
        if rotor.speed_max is not None and rotor.speed_min > rotor.speed_max:
            raise DesignError(
                data.key("speed_min"),
                f"speed_min {rotor.speed_min:g} exceeds speed_max {rotor.speed_max:g}",
            )
        data.finish()
    vehicle = Vehicle(
        inertia=table.vector("inertia", required=True, positive=True),
        arm_length=table.number("arm_length", None, positive=True),
        configuration=table.choice("configuration", "+", CONFIGURATIONS),
        mass=table.number("mass", None, positive=True),
        rotor=rotor,
    )
    table.finish()
    return vehicle


def _observer(table: TableReader) -> Observer:
    scaling = None
    if table.has("scaling"):
        data = table.table("scaling")
        scaling = ObserverScaling(
            law=data.choice("law", "linear", SCALING_LAWS),
            rho=data.number("rho", required=True, positive=True),
            k1_base=data.vector("k1_base", required=data.raw("law") != "bandwidth")
            or (0.0, 0.0, 0.0),
            k2_base=data.vector("k2_base", required=True),
        )
        data.finish()
        k1_array, k2_array = scaled_gains(
            scaling.law, scaling.rho, scaling.k1_base, scaling.k2_base
        )
        derived = (tuple(map(float, k1_array)), tuple(map(float, k2_array)))
        for name, value in zip(("k1", "k2"), derived, strict=True):
            given = table.vector(name)
            if given is not None and not all(
                math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
                for a, b in zip(given, value, strict=True)
            ):
                raise DesignError(
                    table.key(name),
                    f"{describe_value(list(given))} disagrees with observer.scaling, which gives "
                    f"{describe_value(list(value))}",
                )
        k1, k2 = derived
    else:
        k1 = table.vector("k1", required=True)
        k2 = table.vector("k2", required=True)
    table.finish()
    return Observer(k1=k1, k2=k2, scaling=scaling)


def _controller(table: TableReader) -> Controller:
    controller = Controller(
        alpha=table.vector("alpha", required=True, length=6),
        law=table.choice("law", "constant", CONTROL_LAWS),
        beta=table.vector("beta", (1.0, 1.0, 1.0), positive=True),
        switching=table.choice("switching", "sign", SWITCHING_VARIANTS),
        boundary_layer=table.number("boundary_layer", 0.0, nonnegative=True),
    )
    if controller.switching != "sign" and controller.boundary_layer <= 0:
        raise DesignError(
            table.key("boundary_layer"),
            f'must be positive for switching = "{controller.switching}", '
            f"got {controller.boundary_layer:g}",
        )
    table.finish()
    return controller


def _disturbance(table: TableReader) -> Disturbance:
    terms = []
    raw_terms = table.raw("terms", [])
    if not isinstance(raw_terms, list):
        raise DesignError(table.key("terms"), f"expected an array of tables, got {raw_terms!r}")
    for index, item in enumerate(raw_terms):
        data = TableReader(item, f"{table.key('terms')}[{index}]")
        kind = data.choice("kind", "constant", TERM_KINDS)
        terms.append(
            DisturbanceTerm(
                kind=kind,
                value=data.vector("value", required=True),
                start=data.number("start", 0.0, nonnegative=True),
                frequency=data.vector("frequency", (0.0, 0.0, 0.0), nonnegative=True),
                phase=data.vector("phase", (0.0, 0.0, 0.0)),
            )
        )
        data.finish()
    expression = None
    if table.has("expression"):
        data = table.table("expression")
        compiled = []
        for axis in AXES:
            key = data.key(axis)
            text = data.raw(axis, "0")
            try:
                compiled.append(parse_expression(text))
            except ExpressionError as error:
                raise DesignError(key, str(error)) from None
        data.finish()
        expression = tuple(compiled)
    disturbance = Disturbance(
        model=table.choice("model", "none", DISTURBANCE_MODELS),
        terms=tuple(terms),
        expression=expression,
        rate_bound=table.vector("rate_bound", None, nonnegative=True),
        envelope_attitude=table.number("envelope_attitude", 0.6, positive=True),
        envelope_rate=table.number("envelope_rate", 1.0, positive=True),
    )
    table.finish()
    return disturbance


def _mismatch(table: TableReader) -> Mismatch:
    mismatch = Mismatch(
        epsilon=table.vector("epsilon", None),
        interval=table.interval("interval", (-0.2, 0.2)),
        envelope_interval=table.interval("envelope_interval", (-0.5, 0.5)),
    )
    for name in ("interval", "envelope_interval"):
        if getattr(mismatch, name)[0] <= -1.0:
            raise DesignError(table.key(name), "ε ≤ −1 makes the observer inertia non-positive")
    if mismatch.epsilon is not None and min(mismatch.epsilon) <= -1.0:
        raise DesignError(table.key("epsilon"), "ε ≤ −1 makes the observer inertia non-positive")
    table.finish()
    return mismatch


def _simulation(table: TableReader) -> Simulation:
    noise_table = table.table("noise")
    noise = Noise(
        gyro=noise_table.number("gyro", 0.0, nonnegative=True),
        attitude=noise_table.number("attitude", 0.0, nonnegative=True),
    )
    noise_table.finish()
    zero = (0.0, 0.0, 0.0)
    simulation = Simulation(
        duration=table.number("duration", 10.0, positive=True),
        step=table.number("step", 1e-3, positive=True),
        kinematics=table.choice("kinematics", "paper", KINEMATICS),
        initial_attitude=table.vector("initial_attitude", zero),
        initial_rates=table.vector("initial_rates", zero),
        initial_rate_estimate=table.vector("initial_rate_estimate", zero),
        initial_disturbance_estimate=table.vector("initial_disturbance_estimate", zero),
        target=table.vector("target", zero),
        sample_rate=table.number("sample_rate", None, positive=True),
        noise=noise,
        transient=table.number("transient", 5.0, nonnegative=True),
        seed=table.integer("seed", 0),
    )
    if simulation.step > simulation.duration:
        raise DesignError(table.key("step"), f"{simulation.step:g} s exceeds the duration")
    if simulation.transient >= simulation.duration:
        raise DesignError(
            table.key("transient"), f"{simulation.transient:g} s is not before the end"
        )
    table.finish()
    return simulation


def _requirements(table: TableReader) -> Requirements:
    names = Requirements.__dataclass_fields__
    values = {}
    for name in table.data:
        if name not in names:
            raise DesignError(table.key(name), "unknown requirement")
        values[name] = table.number(name, positive=True)
    table.finish()
    return Requirements(**values)


def design_from_dict(data: dict[str, Any], source: DesignSource | None = None) -> Design:
    """Validate plain data (a parsed TOML document) and build a :class:`Design`."""
    root = TableReader(data, "")
    root.raw("preset")
    name = root.text("name")
    if not name.strip():
        raise DesignError("name", "required but missing or empty")
    design = Design(
        name=name,
        description=root.text("description"),
        vehicle=_vehicle(root.table("vehicle")),
        observer=_observer(root.table("observer")),
        controller=_controller(root.table("controller")),
        disturbance=_disturbance(root.table("disturbance")),
        mismatch=_mismatch(root.table("mismatch")),
        simulation=_simulation(root.table("simulation")),
        montecarlo=_montecarlo(root.table("montecarlo")),
        requirements=_requirements(root.table("requirements")),
        source=source,
    )
    root.finish()
    return design


def _montecarlo(table: TableReader) -> MonteCarlo:
    result = MonteCarlo(
        samples=table.integer("samples", 200, minimum=1),
        seed=table.integer("seed", 1),
        disturbance_scale=table.interval("disturbance_scale", (1.0, 1.0)),
        disturbance_bias=table.interval("disturbance_bias", (0.0, 0.0)),
    )
    table.finish()
    return result


def _switch_gain_source(observer: dict[str, Any], incoming: set[str]) -> None:
    """Let gains given later replace a scaling law given earlier, and the reverse.

    Explicit ``k1``/``k2`` replace a law (the other gain keeps the law's value); a new
    ``scaling`` table replaces explicit gains.
    """
    if "scaling" in incoming and not incoming & {"k1", "k2"}:
        observer.pop("k1", None)
        observer.pop("k2", None)
    elif incoming & {"k1", "k2"} and isinstance(observer.get("scaling"), dict):
        scaling = observer.pop("scaling")
        try:
            k1, k2 = scaled_gains(
                scaling.get("law", "linear"),
                scaling["rho"],
                scaling.get("k1_base", 0.0),
                scaling["k2_base"],
            )
        except (KeyError, TypeError, ValueError):
            return
        observer.setdefault("k1", [float(value) for value in k1 * [1.0, 1.0, 1.0]])
        observer.setdefault("k2", [float(value) for value in k2 * [1.0, 1.0, 1.0]])


def _merge(base: dict[str, Any], update: dict[str, Any]) -> dict[str, Any]:
    merged = copy.deepcopy(base)
    if isinstance(merged.get("observer"), dict) and isinstance(update.get("observer"), dict):
        _switch_gain_source(merged["observer"], set(update["observer"]))
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


_KEY_PATTERN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")


def apply_override(data: dict[str, Any], override: str) -> dict[str, Any]:
    """Apply one ``dotted.key=value`` override; the value is read as a TOML value.

    A value that is not valid TOML is taken as a bare string, so that
    ``--set name=trial`` works; validation then judges it like any file entry.
    """
    origin = f"--set {override}"
    if "=" not in override:
        raise DesignError("", "expected dotted.key=value", source=origin)
    key, text = (part.strip() for part in override.split("=", 1))
    if not _KEY_PATTERN.match(key):
        raise DesignError(key or "<empty>", "not a dotted key path", source=origin)
    if not text:
        raise DesignError(key, "missing value", source=origin)
    try:
        value = tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        value = text
    result = copy.deepcopy(data)
    cursor = result
    parts = key.split(".")
    if len(parts) >= 2 and parts[0] == "observer" and isinstance(result.get("observer"), dict):
        _switch_gain_source(result["observer"], {parts[1]})
    for depth, part in enumerate(parts[:-1]):
        child = cursor.setdefault(part, {})
        if not isinstance(child, dict):
            raise DesignError(".".join(parts[: depth + 1]), "is not a table", source=origin)
        cursor = child
    cursor[parts[-1]] = value
    return result


def _preset_text(name: str) -> str:
    if name not in available_presets():
        known = ", ".join(available_presets())
        raise DesignError("preset", f'unknown preset "{name}" (available: {known})')
    return resources.files(_PRESETS).joinpath(f"{name}.toml").read_text(encoding="utf-8")


def load_design(reference: str | Path, overrides: tuple[str, ...] | list[str] = ()) -> Design:
    """Load a design from a file path or a preset name, applying ``--set`` overrides.

    Parameters
    ----------
    reference : str or Path
        A TOML file path, or the name of a bundled preset such as ``"paper"``.
    overrides : sequence of str
        ``dotted.key=value`` overrides applied in order after the file, for example
        ``"observer.k1=20"``.

    Returns
    -------
    Design

    Raises
    ------
    DesignError
        For a missing file, malformed TOML, an unknown key, a wrong type, a non-finite or
        out-of-range number, a wrong-length vector, an interval with min > max or a bad
        override; the message names the key path, the value, the file and the line.

    Examples
    --------
    >>> design = load_design("paper", ["observer.k1=20"])
    >>> design.observer.k1
    (20.0, 20.0, 20.0)
    """
    path = Path(reference)
    is_file = path.suffix == ".toml" or path.exists() or "/" in str(reference)
    if is_file:
        origin = str(reference)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise DesignError("", "no such design file", source=origin) from None
        except (IsADirectoryError, PermissionError, UnicodeDecodeError) as error:
            raise DesignError("", f"cannot read: {error.__class__.__name__}", origin) from None
    else:
        origin = f"preset:{reference}"
        text = _preset_text(str(reference))
    data = read_toml(text, origin)
    preset = data.get("preset")
    base: dict[str, Any] = {}
    if preset is not None:
        if not isinstance(preset, str):
            raise locate_error(
                DesignError("preset", f"expected a string, got {preset!r}"), text, origin
            )
        try:
            base = read_toml(_preset_text(preset), f"preset:{preset}")
        except DesignError as error:
            raise locate_error(error, text, origin) from None
        base.pop("preset", None)
    merged = _merge(base, data)
    for override in overrides:
        merged = apply_override(merged, override)
    source = DesignSource(
        origin=origin,
        text=text,
        sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
        preset=preset,
        overrides=tuple(overrides),
    )
    try:
        return design_from_dict(merged, source)
    except DesignError as error:
        if any(item.split("=", 1)[0].strip() == error.key for item in overrides):
            raise error.located(f"--set {error.key}", None) from None
        raise locate_error(error, text, origin) from None
