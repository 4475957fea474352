"""The figures of a section, kept in the report's disk cache under exactly what they are drawn from.

A section's figures are a function of the results document, the section's artifacts (the
arrays its figures plot), the toolbox's code, the drawing libraries and the font: the same
inputs draw the same bytes (:func:`pidob_design.report.figures.finish` is deterministic). An
entry is therefore keyed on all of them (:func:`figure_parts`):

- the results document without its provenance, which the figures are not given (it holds the
  generation time), as sorted JSON;
- a fingerprint of the artifacts: their pickle, each value written out wherever it occurs
  (shared or not), each array by its values alone (not its flags), with the wall-clock
  timings a run records (:data:`TIMING_FIELDS`) left out, as no figure draws them and they
  differ from run to run;
- the versions of matplotlib, numpy, scipy and python-control, the font file matplotlib draws
  the report's text with, matplotlib's settings (the report's style over the user's own) and
  the source of the whole package.

A design built again unchanged reads its figures back; an edited design, an edited module or
an upgrade draws them afresh. The figures are the bytes a drawing would give, tested on the
bundled and the small quadrotor designs.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import pickle
import sys
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib import font_manager

import pidob_design
from pidob_design.report.disk_cache import (
    library_versions,
    read_object,
    source_text,
    store_object,
)
from pidob_design.report.figures import Figure, report_style

__all__ = [
    "FIGURE_CACHE_KIND",
    "TIMING_FIELDS",
    "figure_inputs",
    "figure_parts",
    "keep_figures",
    "kept_figures",
]

FIGURE_CACHE_KIND = "figures"
"""Sub-folder of the disk cache holding the drawn figures, one entry per section."""

TIMING_FIELDS = frozenset({"elapsed"})
"""Dataclass fields that record how long a run took (s, wall clock), not what it computed."""

_UNSEEN = ("provenance",)
"""Entries of the results document the figures are not given."""


def figure_inputs(results: Mapping[str, Any]) -> dict[str, Any]:
    """The results document as the figures see it: without :data:`_UNSEEN`."""
    return {key: value for key, value in results.items() if key not in _UNSEEN}


def _state(kind: str, *state: Any) -> None:
    """Stands for a value in a fingerprint (never called: fingerprints are not loaded)."""


class _Fingerprinter(pickle.Pickler):
    """Pickles arrays as their type, shape and values (not their flags, which protocol 5
    writes), and dataclasses as their class name and fields, less :data:`TIMING_FIELDS`."""

    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, np.ndarray):
            values = obj.tolist() if obj.dtype.hasobject else np.ascontiguousarray(obj).tobytes()
            return _state, ("array", obj.dtype.str, obj.shape, values)
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            state = tuple(
                (field.name, getattr(obj, field.name))
                for field in dataclasses.fields(obj)
                if field.name not in TIMING_FIELDS
            )
            return _state, (type(obj).__qualname__, state)
        return NotImplemented


def _fingerprint(artifacts: Any) -> str | None:
    """SHA-256 (hex) of ``artifacts`` less their timings, or None if they cannot be pickled."""
    buffer = io.BytesIO()
    pickler = _Fingerprinter(buffer, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.fast = True  # no memo: equal values pickle alike whether or not they are shared
    try:
        pickler.dump(artifacts)
    except (pickle.PicklingError, TypeError, AttributeError, ValueError, RecursionError):
        return None
    return hashlib.sha256(buffer.getvalue()).hexdigest()


@lru_cache(maxsize=1)
def _drawing_code() -> tuple[str, ...]:
    """What besides their inputs decides the figures: libraries, font and the package's code."""
    versions = library_versions(("matplotlib", "numpy", "scipy", "control"))
    with report_style():
        font = Path(font_manager.findfont(matplotlib.rcParams["font.family"][0]))
    try:
        font_identity = f"{font} {font.stat().st_size} {font.stat().st_mtime_ns}"
    except OSError:
        font_identity = str(font)
    package = Path(pidob_design.__file__).parent
    source = hashlib.sha256(source_text([package]).encode("utf-8")).hexdigest()
    return (*versions, f"python {sys.version}", font_identity, source)


def figure_parts(
    section: str, results: Mapping[str, Any], artifacts: Any
) -> tuple[str, ...] | None:
    """The key parts of the figures of ``section``, or None when they cannot be kept.

    Parameters
    ----------
    section : str
        The section's key.
    results : Mapping
        The figures' view of the results document (:func:`figure_inputs`).
    artifacts : object
        The section's artifacts.
    """
    fingerprint = _fingerprint(artifacts)
    if fingerprint is None:
        return None
    try:
        document = json.dumps(results, sort_keys=True, allow_nan=True)
    except (TypeError, ValueError):
        return None
    digest = hashlib.sha256(document.encode("utf-8")).hexdigest()
    return (*_drawing_code(), _style(), section, digest, fingerprint)


def _style() -> str:
    """The matplotlib settings the figures are drawn with: the report's style over the user's
    own (a ``matplotlibrc``, or settings changed in this session)."""
    with report_style():
        settings = sorted((key, repr(value)) for key, value in matplotlib.rcParams.items())
    return hashlib.sha256(repr(settings).encode("utf-8")).hexdigest()


def kept_figures(parts: tuple[str, ...] | None) -> list[Figure] | None:
    """The figures kept under ``parts``, or None (none kept, unkeyable, or the cache off)."""
    if parts is None:
        return None
    kept = read_object(FIGURE_CACHE_KIND, parts, expected=tuple, classes=(Figure,))
    if kept is None or not all(type(item) is Figure for item in kept):
        return None
    return list(kept)


def keep_figures(parts: tuple[str, ...] | None, figures: list[Figure]) -> None:
    """Keep ``figures`` under ``parts`` (nothing when unkeyable or with the cache off)."""
    if parts is not None:
        store_object(FIGURE_CACHE_KIND, parts, tuple(figures))
