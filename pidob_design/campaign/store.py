"""The chunk store: one Parquet file per completed chunk, written atomically.

Layout of a campaign folder::

    OUT/manifest.json              campaign fingerprint, chunk plan, spec (written first)
    OUT/chunks/chunk-000042.parquet   one row per Monte Carlo sample of chunk 42

Why Parquet rather than NPZ: a campaign's raw results are a table (one row per closed-loop run,
a column per metric and axis) that grows to tens of millions of rows. Parquet is columnar and
typed (``int64`` seeds, ``bool`` flags, ``float64`` metrics stored bit-exactly), compressed,
carries key–value metadata in each file (the campaign fingerprint, the chunk's cell and
sample range and the integration step its runs took, so that ``--resume`` can verify every file
it reuses), and the folder of chunk
files is one dataset for pandas, polars, DuckDB, Spark or ``pyarrow.dataset`` without any
conversion or loading everything into memory. NPZ would be numpy-only, untyped beyond dtypes,
with no per-file metadata and no way to query across files.

Each file is serialised in memory and published with
:func:`~pidob_design.atomic.atomic_write_bytes`, so a reader (or a resumed run) sees a complete
chunk or none. Writes happen in the client process, not on the workers, so remote dask workers
need no shared file system.

pyarrow is a core dependency, imported lazily when a store is opened so that the rest of the
command line does not pay for it; a broken installation is reported as a usage error.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pidob_design.atomic import atomic_write_bytes, atomic_write_text
from pidob_design.errors import UsageError

__all__ = ["STORE_FORMAT", "ChunkStore"]

STORE_FORMAT = 2
"""Version of the on-disk layout; part of the manifest. 2: each chunk's metadata records the
integration step of its cell (format 1 chunks do not, so ``--resume`` refuses their folders)."""

_CHUNK_NAME = re.compile(r"^chunk-(\d{6,})\.parquet$")
_METADATA_KEY = b"pidob.campaign"


def _pyarrow() -> tuple[ModuleType, ModuleType]:
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:  # pragma: no cover - depends on the installation
        raise UsageError(
            "campaign results are stored as Parquet, which needs pyarrow: pip install pyarrow"
        ) from None
    return pyarrow, pyarrow.parquet


class ChunkStore:
    """A folder of per-chunk Parquet files plus a manifest.

    Parameters
    ----------
    folder : path-like
        The campaign output folder (created when needed).
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.chunk_folder = self.folder / "chunks"
        self.manifest_path = self.folder / "manifest.json"
        self._arrow, self._parquet = _pyarrow()

    def chunk_path(self, index: int) -> Path:
        """Path of chunk ``index``."""
        return self.chunk_folder / f"chunk-{index:06d}.parquet"

    def read_manifest(self) -> dict[str, Any] | None:
        """The manifest, or ``None`` when the folder holds none (or an unreadable one)."""
        try:
            return json.loads(self.manifest_path.read_text(encoding="utf-8"))
        except (FileNotFoundError, json.JSONDecodeError, UnicodeDecodeError):
            return None

    def start(self, manifest: Mapping[str, Any], *, resume: bool) -> None:
        """Prepare the folder for a run with ``manifest``.

        Without ``resume`` every stored chunk is removed first. With ``resume`` the stored
        manifest must carry the same store format and fingerprint.

        Raises
        ------
        UsageError
            If ``resume`` is asked for and the folder holds another campaign's results, or
            results in another store format.
        """
        self.chunk_folder.mkdir(parents=True, exist_ok=True)
        for stray in self.chunk_folder.glob(".chunk-*"):
            with contextlib.suppress(FileNotFoundError):
                stray.unlink()
        if resume:
            stored = self.read_manifest()
            if stored is not None and stored.get("format") != manifest["format"]:
                raise UsageError(
                    f"--resume: {self.folder} was written in store format "
                    f"{stored.get('format')}, this version writes format {manifest['format']} "
                    "(its chunks record their integration step); run without --resume to "
                    "start over"
                )
            if stored is not None and stored.get("fingerprint") != manifest["fingerprint"]:
                raise UsageError(
                    f"--resume: {self.folder} holds results of a different campaign (or of "
                    "different designs, seeds or chunking); run without --resume to start over"
                )
        else:
            for path in self.chunk_folder.iterdir():
                if _CHUNK_NAME.match(path.name):
                    path.unlink()
        atomic_write_text(
            self.manifest_path, json.dumps(dict(manifest), indent=2, allow_nan=False) + "\n"
        )

    def write_chunk(
        self, index: int, columns: Mapping[str, NDArray[Any]], metadata: Mapping[str, Any]
    ) -> Path:
        """Write one chunk's columns (equal-length 1-D arrays) atomically.

        Parameters
        ----------
        index : int
            Chunk index.
        columns : mapping of str to ndarray
            One entry per column.
        metadata : mapping
            JSON-safe metadata stored in the file (fingerprint, cell, sample range,
            integration step).
        """
        arrow, parquet = self._arrow, self._parquet
        table = arrow.table({name: np.asarray(value) for name, value in columns.items()})
        table = table.replace_schema_metadata({_METADATA_KEY: json.dumps(dict(metadata))})
        buffer = io.BytesIO()
        parquet.write_table(table, buffer, compression="zstd")
        return atomic_write_bytes(self.chunk_path(index), buffer.getvalue())

    def read_chunk(self, index: int) -> tuple[dict[str, Any], dict[str, NDArray[Any]]] | None:
        """Return (metadata, columns) of chunk ``index``, or ``None`` if absent or unreadable."""
        path = self.chunk_path(index)
        if not path.exists():
            return None
        try:
            table = self._parquet.read_table(path)
        except (OSError, self._arrow.ArrowInvalid):
            return None
        raw = (table.schema.metadata or {}).get(_METADATA_KEY)
        if raw is None:
            return None
        columns = {name: table.column(name).to_numpy() for name in table.column_names}
        return json.loads(raw), columns

    def completed(self, expected: Mapping[int, Mapping[str, Any]]) -> set[int]:
        """Indices of stored chunks whose metadata equals ``expected[index]``.

        A chunk file left by another plan, an older campaign or a damaged write is not
        counted and will be recomputed.
        """
        done = set()
        for path in self.chunk_folder.glob("chunk-*.parquet"):
            match = _CHUNK_NAME.match(path.name)
            if match is None or int(match.group(1)) not in expected:
                continue
            index = int(match.group(1))
            try:
                metadata = self._parquet.read_schema(path).metadata or {}
            except (OSError, self._arrow.ArrowInvalid):
                continue
            raw = metadata.get(_METADATA_KEY)
            if raw is not None and json.loads(raw) == dict(expected[index]):
                done.add(index)
        return done

    def read_all(self, indices: Iterable[int]) -> dict[str, NDArray[Any]]:
        """Concatenate the columns of chunks ``indices`` (in the order given)."""
        parts = []
        for index in indices:
            found = self.read_chunk(index)
            if found is None:
                raise UsageError(f"chunk {index} is missing from {self.chunk_folder}")
            parts.append(found[1])
        if not parts:
            return {}
        return {name: np.concatenate([part[name] for part in parts]) for name in parts[0]}
