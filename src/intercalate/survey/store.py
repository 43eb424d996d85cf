"""What identifies a survey row, and the SQLite store that keeps the rows.

A row of a survey is one T1 transition: one edge of one tissue, computed with one set of
settings by one task function. It is identified by four keys:

``task``
    the task function's name (``module:qualname``, or its ``task_name`` attribute, which a task
    can set to carry a version, e.g. ``"barrier/v2"``);
``tissue_key``
    :attr:`TissueSpec.key`, a hash of the spec's canonical JSON (the tissue id);
``settings_key``
    :attr:`SurveySettings.key`, a hash of the settings' canonical JSON;
``edge_id``
    the edge's index in the relaxed tissue; ``-1`` marks a row for the whole tissue (the
    tissue could not be built, so none of its edges could be listed).

Rows made with different settings or tasks therefore never mix, and a re-run finds the rows
it already has by key. Rows are written by one process only (the survey's parent), one
transaction per finished chunk, in WAL mode: a kill at any moment leaves every committed row
in place and the database consistent.

``seconds`` (wall time of the row in its worker), ``cpu_seconds`` (that worker's CPU time:
on shared or niced cores the honest cost; absent from rows of stores made before it, which
gain the column when opened), ``host`` and ``finished_at`` are stored but are not part of what
makes two rows equal (:data:`NONDETERMINISTIC_FIELDS`, :func:`comparable`).
"""

from __future__ import annotations

import csv
import json
import math
import os
import socket
import sqlite3
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..keys import canonical_json, plain, stable_key
from ..recipe import METHODS, TissueSpec
from ..task import SurveySettings

__all__ = [
    "METHODS",
    "NONDETERMINISTIC_FIELDS",
    "RESULT_FIELDS",
    "STATUSES",
    "StoreError",
    "SurveySettings",
    "SurveyStore",
    "Table",
    "TissueSpec",
    "canonical_json",
    "comparable",
    "stable_key",
]

SCHEMA_VERSION = 1

#: Values of the ``status`` column. A usable but suspect row is ``ok`` with ``flagged`` set.
STATUSES = ("ok", "failed")

# --------------------------------------------------------------------------------------------
# row schema
# --------------------------------------------------------------------------------------------

# (name, kind) with kind one of "int", "float", "bool", "str", "json".
KEY_FIELDS = (("task", "str"), ("tissue_key", "str"), ("settings_key", "str"), ("edge_id", "int"))
TISSUE_FIELDS = (
    ("n_cells", "int"),
    ("seed", "int"),
    ("method", "str"),
    ("packing_fraction", "float"),
    ("params", "json"),
)
#: The fields a task reports for a transition (anything else it reports goes into ``extra``).
#: E1, E2 are the cells that share the edge (and lose contact), S1, S2 the cells at its ends
#: (which gain contact); Z_* their numbers of neighbours; L the initial edge length; L_peak the
#: signed edge length at which the energy peaked; U_A, U_C the energies of the two end states.
RESULT_FIELDS = (
    ("E1", "int"),
    ("E2", "int"),
    ("S1", "int"),
    ("S2", "int"),
    ("Z_E1", "int"),
    ("Z_E2", "int"),
    ("Z_S1", "int"),
    ("Z_S2", "int"),
    ("Q_S", "float"),
    ("L", "float"),
    ("barrier", "float"),
    ("L_peak", "float"),
    ("U_A", "float"),
    ("U_C", "float"),
    ("converged", "bool"),
    ("iterations", "int"),
    ("protocol_barrier", "float"),
    ("protocol_length", "float"),
    ("c_stable", "bool"),
    ("flagged", "bool"),
    ("n_collapsed", "int"),
    ("passive_t1", "int"),
    ("evaluations", "int"),
)
STATUS_FIELDS = (("status", "str"), ("reason", "str"), ("extra", "json"))
RUN_FIELDS = (
    ("seconds", "float"),
    ("cpu_seconds", "float"),
    ("host", "str"),
    ("finished_at", "float"),
)

#: Fields that differ between two runs of the same inputs; excluded by :func:`comparable`.
NONDETERMINISTIC_FIELDS = tuple(name for name, _ in RUN_FIELDS)

ALL_FIELDS = KEY_FIELDS + TISSUE_FIELDS + RESULT_FIELDS + STATUS_FIELDS + RUN_FIELDS
_KIND = dict(ALL_FIELDS)
_SQL_TYPE = {"int": "INTEGER", "bool": "INTEGER", "float": "REAL", "str": "TEXT", "json": "TEXT"}
_TASK_FIELDS = {name for name, _ in RESULT_FIELDS} | {
    "status",
    "reason",
    "seconds",
    "cpu_seconds",
    "host",
}


def comparable(rows: Iterable[Mapping]) -> list[dict]:
    """Rows without :data:`NONDETERMINISTIC_FIELDS`, for comparing two runs."""
    return [{k: v for k, v in r.items() if k not in NONDETERMINISTIC_FIELDS} for r in rows]


def _to_sql(name: str, value: Any) -> Any:
    kind = _KIND[name]
    if value is None:
        return None
    if isinstance(value, np.generic):
        value = value.item()
    if kind == "json":
        return json.dumps(plain(value), sort_keys=True, separators=(",", ":"))
    if kind == "bool":
        return int(bool(value))
    if kind == "int":
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(f"{name} must be an integer, got {value!r}")
        return int(value)
    if kind == "float":
        value = float(value)
        return None if math.isnan(value) else value  # SQLite has no NaN: it becomes NULL
    return str(value)


def _from_sql(name: str, value: Any) -> Any:
    if value is None:
        return None
    kind = _KIND[name]
    if kind == "json":
        return json.loads(value)
    if kind == "bool":
        return bool(value)
    if kind == "float":
        return float(value)
    return value


# --------------------------------------------------------------------------------------------
# table
# --------------------------------------------------------------------------------------------


class Table(dict):
    """A column table: column name -> 1-d numpy array, all of one length.

    Integer columns are ``int64`` with ``-1`` for a missing value, float columns ``float64``
    with NaN, bool columns ``bool`` (missing is ``False``), text columns ``str``. ``params``
    is spread into one ``param_<name>`` column per model parameter; ``extra`` stays JSON text.
    No pandas needed; ``pandas.DataFrame(table)`` works where pandas is installed.
    """

    summary: Any = None  # set by survey()

    @classmethod
    def from_rows(cls, rows: Sequence[Mapping]) -> Table:
        """A table of result rows (dicts with the store's fields, e.g. :meth:`SurveyStore.rows`).

        Parameters
        ----------
        rows : sequence of mapping
            One dict per transition; missing fields become the column's missing value, the
            ``params`` dict is spread into ``param_<name>`` columns (float when every value is
            a number or None, else text).

        Returns
        -------
        Table
        """
        t = cls()
        param_names = sorted({k for r in rows for k in (r.get("params") or {})})
        for name, kind in ALL_FIELDS:
            values = [r.get(name) for r in rows]
            if name == "params":
                for p in param_names:
                    vals = [(r.get("params") or {}).get(p) for r in rows]
                    numeric = all(
                        v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
                        for v in vals
                    )
                    if numeric:
                        t[f"param_{p}"] = np.array(
                            [np.nan if v is None else float(v) for v in vals], dtype=float
                        )
                    else:
                        t[f"param_{p}"] = np.array(
                            [json.dumps(v) if not isinstance(v, str) else v for v in vals],
                            dtype=str,
                        )
                continue
            if kind == "int":
                t[name] = np.array([-1 if v is None else v for v in values], dtype=np.int64)
            elif kind == "float":
                t[name] = np.array([np.nan if v is None else v for v in values], dtype=float)
            elif kind == "bool":
                t[name] = np.array([bool(v) for v in values], dtype=bool)
            elif kind == "json":
                t[name] = np.array(
                    ["" if v is None else json.dumps(v, sort_keys=True) for v in values],
                    dtype=str,
                )
            else:
                t[name] = np.array(["" if v is None else str(v) for v in values], dtype=str)
        return t

    @property
    def n_rows(self) -> int:
        """Number of rows (0 for a table without columns)."""
        return len(next(iter(self.values()))) if self else 0

    def records(self) -> list[dict]:
        """The rows as a list of dicts of Python scalars (NaN as ``None``, so that equal
        tables give equal records)."""
        cols = list(self)

        def py(v):
            v = v.item()
            return None if isinstance(v, float) and math.isnan(v) else v

        return [{c: py(self[c][i]) for c in cols} for i in range(self.n_rows)]

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the table as CSV (floats in full precision, missing values empty)."""
        _write_csv(path, list(self), self.records())

    def to_parquet(self, path: str | os.PathLike) -> None:
        """Write the table as Parquet; needs ``pyarrow``."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as exc:
            raise ImportError(
                "Parquet export needs pyarrow, which is not installed "
                "(pip install pyarrow); to_csv needs nothing"
            ) from exc
        pq.write_table(pa.table({k: pa.array(v) for k, v in self.items()}), os.fspath(path))

    def __repr__(self) -> str:
        return f"<Table {self.n_rows} rows x {len(self)} columns>"


def _csv_cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return v


def _write_csv(path, columns, records) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in records:
            w.writerow([_csv_cell(r.get(c)) for c in columns])


# --------------------------------------------------------------------------------------------
# store
# --------------------------------------------------------------------------------------------


class StoreError(RuntimeError):
    """A store file that cannot be used: missing folder, not SQLite, damaged, or foreign."""


#: The tables a survey store holds; a file with any other table belongs to something else.
STORE_TABLES = ("meta", "transitions", "tissues", "settings", "edge_sets")

_SQLITE_MAGIC = b"SQLite format 3\x00"


def check_store_file(path: str | os.PathLike) -> None:
    """Refuse a store path that cannot be a survey store, before anything is written to it.

    A missing file is fine (it will be created) if its folder exists. An existing file must
    be empty, or an SQLite database that passes ``PRAGMA quick_check`` and holds only the
    tables of a survey store, with its ``schema_version``.

    Raises
    ------
    StoreError
        Naming the file and the problem.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise StoreError(f"{path}: the folder {folder} does not exist; create it first")
    if not os.path.exists(path):
        return
    if os.path.isdir(path):
        raise StoreError(f"{path}: is a folder, not a survey store file")
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(_SQLITE_MAGIC))
    except OSError as exc:
        raise StoreError(f"{path}: cannot be read ({exc.strerror or exc})") from exc
    if not head:
        return  # an empty file: SQLite makes a database in it
    if head != _SQLITE_MAGIC:
        raise StoreError(f"{path}: not an SQLite file (is it a survey store?)")
    try:
        # immutable: reading must not create -wal / -shm files next to a file we may refuse
        immutable = "" if os.path.exists(path + "-wal") else "&immutable=1"
        uri = Path(path).resolve().as_uri()
        conn = sqlite3.connect(f"{uri}?mode=ro{immutable}", uri=True)
        try:
            check = conn.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                found = [x for x in str(check).splitlines() if x and not x.startswith("***")]
                more = f" and {len(found) - 1} more problems" if len(found) > 1 else ""
                raise StoreError(
                    f"{path}: the SQLite file is damaged ({found[0] if found else check}{more})"
                )
            tables = {
                r[0]
                for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
                if not r[0].startswith("sqlite_")
            }
            foreign = sorted(tables - set(STORE_TABLES))
            if foreign:
                raise StoreError(
                    f"{path}: an SQLite file of something else (tables {foreign}), not a "
                    "survey store; choose another --store"
                )
            if tables and "meta" not in tables:
                raise StoreError(f"{path}: an SQLite file without a survey store's meta table")
            if "meta" in tables:
                row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'")
                if row.fetchone() is None:
                    raise StoreError(f"{path}: an SQLite file without a schema version")
        finally:
            conn.close()
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{path}: the SQLite file is damaged or unreadable ({exc})") from exc


class SurveyStore:
    """Persistent store of survey rows in one SQLite file.

    Parameters
    ----------
    path : str or path-like
        The database file (created with its schema if missing); ``":memory:"`` for a store
        that lives as long as the object.
    timeout : float
        Seconds to wait for a lock held by another connection (a reader, or a second survey
        writing the same file) before giving up.

    Notes
    -----
    Tables: ``transitions`` (one row per transition, primary key ``(task, tissue_key,
    settings_key, edge_id)``), ``tissues`` (spec JSON by key), ``settings`` (settings JSON by
    key), ``edge_sets`` (the edge ids of a tissue under a task and settings, once known) and
    ``meta``. Each write is one transaction; WAL journaling with ``synchronous=NORMAL``
    survives the death of the writing process at any point (not a power cut, which may lose
    the last transactions but never corrupts the file).

    Examples
    --------
    >>> st = SurveyStore(":memory:")
    >>> spec, settings = TissueSpec(16, seed=3), SurveySettings()
    >>> st.put_rows("demo", spec, settings, [{"edge_id": 0, "barrier": 0.1}])
    1
    >>> st.done_edges("demo", spec, settings)
    {0}
    >>> st.rows()[0]["barrier"]
    0.1
    """

    def __init__(self, path: str | os.PathLike = ":memory:", timeout: float = 30.0):
        self.path = os.fspath(path)
        self._conn = None
        if self.path != ":memory:":
            check_store_file(self.path)
        self._conn = sqlite3.connect(self.path, timeout=timeout, isolation_level=None)
        self._conn.row_factory = sqlite3.Row
        self._conn.execute(f"PRAGMA busy_timeout = {int(timeout * 1000)}")
        if self.path != ":memory:":
            self._conn.execute("PRAGMA journal_mode = WAL")
            self._conn.execute("PRAGMA synchronous = NORMAL")
        self._host = socket.gethostname()
        self._create()

    # -- housekeeping -------------------------------------------------------------------------

    def _create(self) -> None:
        cols = ",\n  ".join(
            f"{name} {_SQL_TYPE[kind]}"
            + (" NOT NULL" if name in ("task", "tissue_key", "settings_key", "edge_id") else "")
            + (" NOT NULL DEFAULT 'ok'" if name == "status" else "")
            for name, kind in ALL_FIELDS
        )
        with self._txn() as c:
            c.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            c.execute(
                f"""CREATE TABLE IF NOT EXISTS transitions (
  {cols},
  PRIMARY KEY (task, tissue_key, settings_key, edge_id)
) WITHOUT ROWID"""
            )
            have = {r[1] for r in c.execute("PRAGMA table_info(transitions)")}
            for name, kind in ALL_FIELDS:  # columns added since a store was made (all optional)
                if name not in have:
                    c.execute(f"ALTER TABLE transitions ADD COLUMN {name} {_SQL_TYPE[kind]}")
            c.execute("CREATE TABLE IF NOT EXISTS tissues (tissue_key TEXT PRIMARY KEY, spec TEXT)")
            c.execute(
                "CREATE TABLE IF NOT EXISTS settings (settings_key TEXT PRIMARY KEY, settings TEXT)"
            )
            c.execute(
                """CREATE TABLE IF NOT EXISTS edge_sets (
  task TEXT NOT NULL, tissue_key TEXT NOT NULL, settings_key TEXT NOT NULL, edge_ids TEXT,
  PRIMARY KEY (task, tissue_key, settings_key)) WITHOUT ROWID"""
            )
            row = c.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
            if row is None:
                c.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
            elif int(row[0]) != SCHEMA_VERSION:
                raise StoreError(
                    f"{self.path}: survey store schema {row[0]}, this code reads "
                    f"{SCHEMA_VERSION}; export it with an older intercalate or start a new store"
                )

    class _Txn:
        def __init__(self, conn):
            self.conn = conn

        def __enter__(self):
            self.conn.execute("BEGIN IMMEDIATE")
            return self.conn

        def __exit__(self, exc_type, exc, tb):
            self.conn.execute("COMMIT" if exc_type is None else "ROLLBACK")
            return False

    def _txn(self) -> SurveyStore._Txn:
        return SurveyStore._Txn(self._conn)

    def close(self) -> None:
        """Close the connection (idempotent)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __repr__(self):
        return f"SurveyStore({self.path!r})"

    # -- specs and settings ---------------------------------------------------------------------

    def register(self, specs: Iterable[TissueSpec], settings: SurveySettings) -> None:
        """Record the specs and settings JSON, so the store explains its own keys."""
        with self._txn() as c:
            c.executemany(
                "INSERT OR IGNORE INTO tissues VALUES (?, ?)",
                [(s.key, json.dumps(s.to_dict(), sort_keys=True)) for s in specs],
            )
            c.execute(
                "INSERT OR IGNORE INTO settings VALUES (?, ?)",
                (settings.key, json.dumps(settings.to_dict(), sort_keys=True)),
            )

    def specs(self) -> list[TissueSpec]:
        """The tissue specs this store has seen."""
        rows = self._conn.execute("SELECT spec FROM tissues ORDER BY tissue_key").fetchall()
        return [TissueSpec.from_dict(json.loads(r[0])) for r in rows]

    def settings(self) -> list[SurveySettings]:
        """The settings this store has seen."""
        rows = self._conn.execute("SELECT settings FROM settings ORDER BY settings_key")
        return [SurveySettings.from_dict(json.loads(r[0])) for r in rows.fetchall()]

    # -- edge sets ------------------------------------------------------------------------------

    def edge_set(self, task: str, spec: TissueSpec, settings: SurveySettings) -> list[int] | None:
        """The edge ids of a tissue once a task has listed them, else ``None``."""
        row = self._conn.execute(
            "SELECT edge_ids FROM edge_sets WHERE task=? AND tissue_key=? AND settings_key=?",
            (task, spec.key, settings.key),
        ).fetchone()
        return None if row is None else json.loads(row[0])

    def put_edge_set(
        self, task: str, spec: TissueSpec, settings: SurveySettings, edge_ids: Iterable[int]
    ) -> None:
        """Record a tissue's edge ids (and drop a whole-tissue failure row, now superseded)."""
        ids = sorted({int(e) for e in edge_ids})
        with self._txn() as c:
            c.execute(
                "INSERT OR REPLACE INTO edge_sets VALUES (?, ?, ?, ?)",
                (task, spec.key, settings.key, json.dumps(ids)),
            )
            c.execute(
                "DELETE FROM transitions WHERE task=? AND tissue_key=? AND settings_key=? "
                "AND edge_id=-1",
                (task, spec.key, settings.key),
            )

    # -- rows -----------------------------------------------------------------------------------

    def put_rows(
        self,
        task: str,
        spec: TissueSpec,
        settings: SurveySettings,
        rows: Iterable[Mapping],
    ) -> int:
        """Store the rows of one tissue in one transaction; returns how many.

        Each row needs ``edge_id``; the :data:`RESULT_FIELDS`, ``status`` (default ``"ok"``),
        ``reason``, ``seconds`` and ``host`` are taken as they are; any other key goes into
        the row's JSON ``extra``. A row already stored under the same key is replaced.
        """
        now = time.time()
        base = {
            "task": task,
            "tissue_key": spec.key,
            "settings_key": settings.key,
            "n_cells": spec.n_cells,
            "seed": spec.seed,
            "method": spec.method,
            "packing_fraction": spec.packing_fraction,
            "params": spec.params,
        }
        records = []
        for row in rows:
            row = dict(row)
            if "edge_id" not in row:
                raise ValueError(f"a survey row needs an edge_id: {row!r}")
            rec = dict(base, edge_id=int(row.pop("edge_id")))
            extra = dict(row.pop("extra", None) or {})
            for k, v in row.items():
                if k in _TASK_FIELDS:
                    rec[k] = v
                else:
                    extra[k] = v
            rec.setdefault("status", "ok")
            if rec["status"] == "flagged":  # legacy: flagged is the row's flag, not a status
                rec["status"], rec["flagged"] = "ok", True
            if rec["status"] not in STATUSES:
                raise ValueError(f"status must be one of {STATUSES}, got {rec['status']!r}")
            rec["extra"] = extra or None
            rec.setdefault("host", self._host)
            rec["finished_at"] = now
            records.append(tuple(_to_sql(name, rec.get(name)) for name, _ in ALL_FIELDS))
        if not records:
            return 0
        names = ", ".join(name for name, _ in ALL_FIELDS)
        marks = ", ".join("?" for _ in ALL_FIELDS)
        with self._txn() as c:
            c.executemany(f"INSERT OR REPLACE INTO transitions ({names}) VALUES ({marks})", records)
        return len(records)

    def _where(self, task=None, tissue_keys=None, settings_key=None, status=None):
        clauses, args = [], []
        if task is not None:
            clauses.append("task = ?")
            args.append(task)
        if settings_key is not None:
            clauses.append("settings_key = ?")
            if isinstance(settings_key, SurveySettings):
                settings_key = settings_key.key
            args.append(settings_key)
        if tissue_keys is not None:
            keys = [k.key if isinstance(k, TissueSpec) else k for k in tissue_keys]
            if not keys:
                clauses.append("0")
            else:
                clauses.append(f"tissue_key IN ({', '.join('?' for _ in keys)})")
                args.extend(keys)
        if status is not None:
            sts = [status] if isinstance(status, str) else list(status)
            clauses.append(f"status IN ({', '.join('?' for _ in sts)})")
            args.extend(sts)
        return (" WHERE " + " AND ".join(clauses)) if clauses else "", args

    def done_edges(
        self,
        task: str,
        spec: TissueSpec,
        settings: SurveySettings,
        include_failed: bool = True,
    ) -> set[int]:
        """Edge ids of a tissue that have a stored row (``edge_id`` -1 included if present).

        With ``include_failed=False``, failed rows do not count as done (so they are computed
        again)."""
        sql = "SELECT edge_id FROM transitions WHERE task=? AND tissue_key=? AND settings_key=?"
        args: list = [task, spec.key, settings.key]
        if not include_failed:
            sql += " AND status != 'failed'"
        return {r[0] for r in self._conn.execute(sql, args).fetchall()}

    def missing(
        self,
        task: str,
        specs: Iterable[TissueSpec],
        settings: SurveySettings,
        edges: Sequence[int] | None = None,
        include_failed: bool = True,
    ) -> dict[str, list[int] | None]:
        """For each spec, the requested edge ids that have no row yet.

        ``edges=None`` asks for all edges of each tissue: a tissue whose edges have not been
        listed yet maps to ``None`` (nothing is known about it), one whose build failed (a
        stored whole-tissue row) to ``[]``. Tissues with nothing missing map to ``[]``.
        """
        out: dict[str, list[int] | None] = {}
        for spec in specs:
            done = self.done_edges(task, spec, settings, include_failed=include_failed)
            wanted = None if edges is None else sorted({int(e) for e in edges})
            if wanted is None:
                wanted = self.edge_set(task, spec, settings)
                if wanted is None:
                    out[spec.key] = [] if -1 in done else None
                    continue
            out[spec.key] = [e for e in wanted if e not in done]
        return out

    def rows(
        self,
        task: str | None = None,
        tissue_keys: Iterable[str | TissueSpec] | None = None,
        settings_key: str | SurveySettings | None = None,
        status: str | Sequence[str] | None = None,
    ) -> list[dict]:
        """Stored rows as dicts (``None`` for missing values), ordered by key."""
        where, args = self._where(task, tissue_keys, settings_key, status)
        cur = self._conn.execute(
            f"SELECT * FROM transitions{where} ORDER BY task, tissue_key, settings_key, edge_id",
            args,
        )
        names = [d[0] for d in cur.description]
        return [{n: _from_sql(n, v) for n, v in zip(names, r, strict=True)} for r in cur.fetchall()]

    def count(self, **filters: Any) -> int:
        """Number of stored rows matching the filters of :meth:`rows`."""
        where, args = self._where(**filters)
        return self._conn.execute(f"SELECT COUNT(*) FROM transitions{where}", args).fetchone()[0]

    def counts(self, **filters: Any) -> dict[str, int]:
        """Number of stored rows of each status, and ``flagged``: rows with the flag set
        (another edge closed on the path), of any status."""
        where, args = self._where(**filters)
        cur = self._conn.execute(
            f"SELECT status, COUNT(*) FROM transitions{where} GROUP BY status", args
        )
        out = dict.fromkeys(STATUSES, 0)
        out.update({s: n for s, n in cur.fetchall()})
        flag = " AND flagged = 1" if where else " WHERE flagged = 1"
        out["flagged"] = self._conn.execute(
            f"SELECT COUNT(*) FROM transitions{where}{flag}", args
        ).fetchone()[0]
        return out

    def table(self, **filters: Any) -> Table:
        """Stored rows as a :class:`Table` (dict of numpy arrays)."""
        return Table.from_rows(self.rows(**filters))

    def to_csv(self, path: str | os.PathLike, **filters: Any) -> None:
        """Export rows (all, or those matching :meth:`rows` filters) to CSV."""
        self.table(**filters).to_csv(path)

    def to_parquet(self, path: str | os.PathLike, **filters: Any) -> None:
        """Export rows to Parquet; needs ``pyarrow``."""
        self.table(**filters).to_parquet(path)

    def integrity_check(self) -> str:
        """SQLite's ``PRAGMA integrity_check`` (``"ok"`` when the file is sound)."""
        return self._conn.execute("PRAGMA integrity_check").fetchone()[0]
