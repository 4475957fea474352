"""Reading design files: TOML in, a validated frozen :class:`Design` out.

Every refusal is a :class:`~pidob_design.errors.DesignError` that names the dotted key path,
the value, and the file and line where they can be found.
"""

from __future__ import annotations

import copy
import hashlib
import os
import re
from importlib import resources
from pathlib import Path
from typing import Any

from pidob_design.design.expression import ExpressionError, parse_expression
from pidob_design.design.laws import scaled_gains
from pidob_design.design.schema import (
    AXES,
    Controller,
    Design,
    DesignSource,
    Disturbance,
    DisturbanceTerm,
    Divergence,
    Mismatch,
    MonteCarlo,
    Noise,
    Observer,
    ObserverScaling,
    ReportOptions,
    Requirements,
    RotorData,
    Simulation,
    Vehicle,
    check_design_name,
    check_step,
    gyro_std_from_density,
    noise_period,
)
from pidob_design.design.tables import (
    TableReader,
    check_nesting,
    did_you_mean,
    locate_error,
    read_file,
    read_toml,
)
from pidob_design.errors import DesignError, MultipleDesignError

__all__ = ["apply_override", "available_presets", "design_from_dict", "load_design"]

_PRESETS = "pidob_design.design.presets"

_ABSENT: Any = object()
"""The default of an entry a file may leave out: the dataclass's own default then applies."""


def _build(table_class: type[Any], /, **values: Any) -> Any:
    """``table_class(**values)`` without the values the file left out, so that each default is
    stated once, in the schema."""
    return table_class(**{name: value for name, value in values.items() if value is not _ABSENT})


def available_presets() -> tuple[str, ...]:
    """Names of the bundled presets, for example ``("paper",)``."""
    folder = resources.files(_PRESETS)
    return tuple(sorted(item.name[:-5] for item in folder.iterdir() if item.name.endswith(".toml")))


def _vehicle(table: TableReader) -> Vehicle:
    rotor = None
    if table.has("rotor"):
        data = table.table("rotor")
        rotor = _build(
            RotorData,
            thrust_coefficient=data.number("thrust_coefficient", required=True),
            torque_coefficient=data.number("torque_coefficient", required=True),
            radius=data.number("radius", required=True),
            air_density=data.number("air_density", _ABSENT),
            speed_min=data.number("speed_min", _ABSENT),
            speed_max=data.number("speed_max", _ABSENT),
            motor_time_constant=data.number("motor_time_constant", _ABSENT),
        )
        data.finish()
    vehicle = _build(
        Vehicle,
        inertia=table.vector("inertia", required=True),
        arm_length=table.number("arm_length", _ABSENT),
        configuration=table.raw("configuration", _ABSENT),
        mass=table.number("mass", _ABSENT),
        rotor=rotor,
        max_torque=table.vector("max_torque", _ABSENT),
    )
    table.finish()
    return vehicle


def _observer(table: TableReader) -> Observer:
    scaling = None
    if table.has("scaling"):
        data = table.table("scaling")
        scaling = ObserverScaling(
            law=data.raw("law", "linear"),
            rho=data.number("rho", required=True),
            k1_base=data.vector("k1_base", required=data.raw("law") != "bandwidth")
            or (0.0, 0.0, 0.0),
            k2_base=data.vector("k2_base", required=True),
        )
        data.finish()
        derived = scaled_gains(scaling.law, scaling.rho, scaling.k1_base, scaling.k2_base)
        # gains given beside the law must agree with it: Observer checks that
        k1, k2 = (
            table.vector(name) or tuple(map(float, gains))
            for name, gains in zip(("k1", "k2"), derived, strict=True)
        )
    else:
        k1 = table.vector("k1", required=True)
        k2 = table.vector("k2", required=True)
    table.finish()
    return Observer(k1=k1, k2=k2, scaling=scaling)


def _controller(table: TableReader) -> Controller:
    controller = _build(
        Controller,
        alpha=table.vector("alpha", required=True, length=6),
        law=table.raw("law", _ABSENT),
        beta=table.vector("beta", _ABSENT),
        switching=table.raw("switching", _ABSENT),
        boundary_layer=table.number("boundary_layer", _ABSENT),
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
        kind = data.raw("kind", "constant")
        fields = {
            "value": data.vector("value", required=True),
            "start": data.number("start", _ABSENT),
            "frequency": data.vector("frequency", _ABSENT),
            "phase": data.vector("phase", _ABSENT),
        }
        try:
            terms.append(_build(DisturbanceTerm, kind=kind, **fields))
        except DesignError as error:  # named by the term's index in the file
            key = data.path + error.key.removeprefix(DisturbanceTerm.PATH)
            raise DesignError(key, error.message) from None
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
    disturbance = _build(
        Disturbance,
        model=table.raw("model", _ABSENT),
        terms=tuple(terms),
        expression=expression,
        rate_bound=table.vector("rate_bound", _ABSENT),
        envelope_attitude=table.number("envelope_attitude", _ABSENT),
        envelope_rate=table.number("envelope_rate", _ABSENT),
    )
    table.finish()
    return disturbance


def _mismatch(table: TableReader) -> Mismatch:
    mismatch = _build(
        Mismatch,
        epsilon=table.vector("epsilon", _ABSENT),
        interval=table.interval("interval", _ABSENT),
        envelope_interval=table.interval("envelope_interval", _ABSENT),
    )
    table.finish()
    return mismatch


def _simulation(table: TableReader) -> Simulation:
    noise_table = table.table("noise")
    gyro = noise_table.number("gyro", None)
    density = noise_table.number("gyro_density", None)
    step = check_step(table.raw("step", Simulation.step), table.key("step"))
    period = noise_period(table.number("sample_rate", Simulation.sample_rate), step)
    if gyro is None:
        # a negative density or period is refused below under its own key; with no period
        # (continuous time, step "auto") Simulation refuses the noise under its key
        derivable = density is not None and density >= 0.0 and period is not None and period > 0
        gyro = gyro_std_from_density(density, period) if derivable else 0.0
    # a σ that disagrees with the density is refused by Simulation, under simulation.noise.gyro
    noise = _build(
        Noise, gyro=gyro, attitude=noise_table.number("attitude", _ABSENT), gyro_density=density
    )
    noise_table.finish()
    divergence_table = table.table("divergence")
    divergence = _build(
        Divergence,
        attitude_limit=divergence_table.number("attitude_limit", _ABSENT),
        torque_limit=divergence_table.vector("torque_limit", _ABSENT),
    )
    divergence_table.finish()
    simulation = _build(
        Simulation,
        duration=table.number("duration", _ABSENT),
        step=step,
        tolerance=table.number("tolerance", _ABSENT),
        kinematics=table.raw("kinematics", _ABSENT),
        initial_attitude=table.vector("initial_attitude", _ABSENT),
        initial_rates=table.vector("initial_rates", _ABSENT),
        initial_rate_estimate=table.vector("initial_rate_estimate", _ABSENT),
        initial_disturbance_estimate=table.vector("initial_disturbance_estimate", _ABSENT),
        target=table.vector("target", _ABSENT),
        sample_rate=table.number("sample_rate", _ABSENT),
        noise=noise,
        transient=table.number("transient", _ABSENT),
        seed=table.raw("seed", _ABSENT),
        divergence=divergence,
    )
    table.finish()
    return simulation


def _requirements(table: TableReader) -> Requirements:
    names = Requirements.__dataclass_fields__
    values = {}
    for name in table.data:
        if name not in names:
            raise DesignError(table.key(name), "unknown requirement" + did_you_mean(name, names))
        if name in Requirements.INTERVALS:
            values[name] = table.interval(name, (0.0, 0.0))
        else:
            values[name] = table.number(name)
    table.finish()
    return Requirements(**values)


def _report(table: TableReader) -> ReportOptions:
    sections = table.raw("sections", _ABSENT)
    if isinstance(sections, list) and all(isinstance(item, str) for item in sections):
        sections = tuple(dict.fromkeys(sections))  # a name listed twice is included once
    table.finish()
    return _build(ReportOptions, sections=sections)


def design_from_dict(data: dict[str, Any], source: DesignSource | None = None) -> Design:
    """Validate plain data (a parsed TOML document) and build a :class:`Design`."""
    root = TableReader(data, "")
    root.raw("preset")
    errors: list[DesignError] = []
    name = description = ""
    try:
        name = root.text("name")
        description = root.text("description")
        check_design_name(name)
    except DesignError as error:
        errors.append(error)
    builders = {
        "vehicle": _vehicle,
        "observer": _observer,
        "controller": _controller,
        "disturbance": _disturbance,
        "mismatch": _mismatch,
        "simulation": _simulation,
        "montecarlo": _montecarlo,
        "requirements": _requirements,
        "report": _report,
    }
    # each table is checked on its own, so that every table's first problem is reported
    parts: dict[str, Any] = {}
    for table_name, build in builders.items():
        try:
            parts[table_name] = build(root.table(table_name))
        except MultipleDesignError as error:
            errors.extend(error.errors)
        except DesignError as error:
            errors.append(error)
    try:
        root.finish()
    except MultipleDesignError as error:
        errors.extend(error.errors)
    except DesignError as error:
        errors.append(error)
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise MultipleDesignError(errors)
    return Design(name=name, description=description, source=source, **parts)


def _montecarlo(table: TableReader) -> MonteCarlo:
    result = _build(
        MonteCarlo,
        samples=table.raw("samples", _ABSENT),
        seed=table.raw("seed", _ABSENT),
        disturbance_scale=table.interval("disturbance_scale", _ABSENT),
        disturbance_bias=table.interval("disturbance_bias", _ABSENT),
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
        value = read_toml(f"value = {text}", origin)["value"]
    except DesignError as error:
        if error.message.startswith("invalid TOML"):
            value = text
        else:
            raise DesignError(key, error.message, source=origin) from None
    try:
        check_nesting(value, None, key)
    except DesignError as error:
        raise DesignError(error.key, error.message, source="--set") from None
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
    is_file = path.suffix == ".toml" or os.path.exists(path) or "/" in str(reference)
    if is_file:
        origin = str(reference)
        text = read_file(reference, "design")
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
    except MultipleDesignError as error:
        raise MultipleDesignError(
            [_attributed(item, overrides, text, origin) for item in error.errors]
        ) from None
    except DesignError as error:
        raise _attributed(error, overrides, text, origin) from None


def _attributed(
    error: DesignError, overrides: tuple[str, ...] | list[str], text: str, origin: str
) -> DesignError:
    """``error`` located at the ``--set`` that gave its key, else at its line of the file."""
    if any(item.split("=", 1)[0].strip() == error.key for item in overrides):
        return error.located(f"--set {error.key}", None)
    return locate_error(error, text, origin)
