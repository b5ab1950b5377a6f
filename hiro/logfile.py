"""The log format ``hiro-log/1``: reading with validation, writing atomically.

A log is one CSV file (one header row, comma separated, ``.`` as decimal point) and an optional
JSON sidecar with the same stem (``run.csv`` + ``run.json``); the full description is in the
README (section *Log format*). Columns:

* ``t`` [s], strictly increasing, shape (n,);
* ``q:<joint>`` [rad or m], ``dq:<joint>`` [rad/s or m/s], ``tau:<joint>`` [N·m or N],
  ``qd:<joint>`` [rad or m] (commanded position), each shape (n,);
* ``f:<sensor>:x|y|z`` and ``fd:<sensor>:x|y|z`` [N], a 3-axis reading (desired force) in the frame
  of link ``<sensor>``, stored as shape (n, 3).

Any other column is carried along in :attr:`Log.extra` and listed in :attr:`Log.ignored`.
A missing value is an empty field: it is an error in ``t`` and ``q:*``; elsewhere it reads as NaN
(e.g. a torque that was not recorded in some rows). A literal ``nan`` or ``inf`` is always an
error. Every problem raises :class:`hiro.errors.LogFormatError` with one line naming the file,
the column and the row (data rows count from 1; ``line`` is the line of the file, the header being
line 1). Reading never modifies the input.
"""

from __future__ import annotations

import io
import json
import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from hiro.atomic import write_atomic
from hiro.errors import LogFormatError, OutputExistsError

FORMAT = "hiro-log/1"

#: Magnitudes beyond which a value "cannot be physical" for the device class this project handles
#: (haptic interfaces, servo rigs): prefix -> (limit, unit).
PHYSICAL_LIMITS = {
    "q": (1.0e3, "rad or m"),
    "dq": (1.0e4, "rad/s or m/s"),
    "tau": (1.0e5, "N·m or N"),
    "qd": (1.0e3, "rad or m"),
    "f": (1.0e5, "N"),
    "fd": (1.0e5, "N"),
}
#: A measured position may lie outside the model's joint limits by at most this much [rad or m]
#: (limits are soft on real devices, and encoders have offsets).
LIMIT_MARGIN = 0.5

_AXES = ("x", "y", "z")
_JOINT_KINDS = ("q", "dq", "tau", "qd")
_SENSOR_KINDS = ("f", "fd")


@dataclass
class Log:
    """One log in memory.

    ``t``: shape (n,) [s]. ``q``, ``dq``, ``tau``, ``qd``: joint name -> shape (n,) arrays, in the
    column order of the file. ``f``, ``fd``: sensor link name -> shape (n, 3) [N].
    ``sidecar``: the parsed JSON sidecar (``{}`` when absent). ``path``: where it was read from.
    ``extra``: ignored columns, name -> shape (n,) arrays (NaN for empty fields).
    """

    t: np.ndarray
    q: dict[str, np.ndarray] = field(default_factory=dict)
    dq: dict[str, np.ndarray] = field(default_factory=dict)
    tau: dict[str, np.ndarray] = field(default_factory=dict)
    qd: dict[str, np.ndarray] = field(default_factory=dict)
    f: dict[str, np.ndarray] = field(default_factory=dict)
    fd: dict[str, np.ndarray] = field(default_factory=dict)
    sidecar: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def joints(self) -> list[str]:
        """Joint names with a ``q:`` column, in file order."""
        return list(self.q)

    @property
    def sensors(self) -> list[str]:
        """Sensor link names with an ``f:`` (or only ``fd:``) column, in file order."""
        return list(dict.fromkeys(list(self.f) + list(self.fd)))

    @property
    def ignored(self) -> list[str]:
        """Columns that are not part of ``hiro-log/1`` and were carried along."""
        return list(self.extra)

    @property
    def n(self) -> int:
        return int(len(self.t))

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    def segment(self, t0: float, t1: float) -> "Log":
        """A copy restricted to ``t0 <= t <= t1`` (time kept as recorded)."""
        m = (self.t >= t0) & (self.t <= t1)
        cut = lambda d: {k: v[m].copy() for k, v in d.items()}  # noqa: E731
        return Log(self.t[m].copy(), cut(self.q), cut(self.dq), cut(self.tau), cut(self.qd),
                   cut(self.f), cut(self.fd), dict(self.sidecar), self.path, cut(self.extra))

    def columns(self) -> list[str]:
        """The CSV header this log writes, in the canonical order."""
        cols = ["t"]
        for j in self.joints:
            for kind in _JOINT_KINDS:
                if j in getattr(self, kind):
                    cols.append(f"{kind}:{j}")
        for kind in _JOINT_KINDS[1:]:  # dq/tau/qd of joints without q cannot happen after read
            for j in getattr(self, kind):
                if j not in self.q:
                    cols.append(f"{kind}:{j}")
        for s in self.sensors:
            for kind in _SENSOR_KINDS:
                if s in getattr(self, kind):
                    cols += [f"{kind}:{s}:{a}" for a in _AXES]
        cols += list(self.extra)
        return cols


def sidecar_path(csv_path: str | Path) -> Path:
    """``run.csv`` -> ``run.json`` (same folder, same stem)."""
    return Path(csv_path).with_suffix(".json")


def _err(path: Path, msg: str) -> LogFormatError:
    return LogFormatError(f"{path}: {msg}")


def _where(path: Path, col: str, row: int) -> str:
    return f"{path}: column {col}, row {row} (line {row + 1})"


def _parse_header(path: Path, header: list[str]) -> dict[str, tuple[str, str, int | None]]:
    """Column name -> (kind, name, axis index or None); raises on malformed / duplicate names."""
    seen: set[str] = set()
    spec: dict[str, tuple[str, str, int | None]] = {}
    for col in header:
        if col == "":
            raise _err(path, f"column {len(seen) + 1} of the header has an empty name")
        if col in seen:
            kind = col.split(":", 1)[0]
            what = "joint" if kind in _JOINT_KINDS else "sensor" if kind in _SENSOR_KINDS else "column"
            raise _err(path, f"column {col}: duplicate {what} column")
        seen.add(col)
        parts = col.split(":")
        if col == "t":
            spec[col] = ("t", "", None)
        elif parts[0] in _JOINT_KINDS and len(parts) == 2 and parts[1]:
            spec[col] = (parts[0], parts[1], None)
        elif parts[0] in _SENSOR_KINDS and len(parts) == 3 and parts[1] and parts[2] in _AXES:
            spec[col] = (parts[0], parts[1], _AXES.index(parts[2]))
        elif parts[0] in _JOINT_KINDS + _SENSOR_KINDS:
            raise _err(path, f"column {col}: malformed name (expected "
                       + ("'<kind>:<joint>'" if parts[0] in _JOINT_KINDS else "'<kind>:<sensor>:x|y|z'") + ")")
        else:
            spec[col] = ("extra", col, None)
    if "t" not in spec:
        raise _err(path, "column t: missing (the time column is required)")
    joints = [n for k, n, _ in spec.values() if k == "q"]
    for col, (kind, name, _) in spec.items():
        if kind in ("dq", "tau", "qd") and name not in joints:
            raise _err(path, f"column q:{name}: missing (column {col} has no position column)")
    if not joints:
        raise _err(path, "column q:<joint>: missing (a log needs at least one joint position column)")
    for kind in _SENSOR_KINDS:
        for name in dict.fromkeys(n for k, n, _ in spec.values() if k == kind):
            for a in _AXES:
                if f"{kind}:{name}:{a}" not in spec:
                    raise _err(path, f"column {kind}:{name}:{a}: missing (a force sensor needs x, y and z)")
    return spec


_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


def _slow_parse(path: Path, header: list[str], lines: list[str], required: set[int]) -> np.ndarray:
    """Cell-by-cell parse that names the first bad cell (used when the fast parse fails)."""
    ncol = len(header)
    out = np.full((len(lines), ncol), np.nan)
    for r, line in enumerate(lines, start=1):
        cells = line.split(",")
        if len(cells) != ncol:
            col = header[min(len(cells), ncol - 1)]
            raise _err(path, f"row {r} (line {r + 1}): has {len(cells)} fields, the header has {ncol} "
                       f"(first affected column {col})")
        for c, cell in enumerate(cells):
            s = cell.strip()
            if s == "":
                if c in required:
                    raise LogFormatError(f"{_where(path, header[c], r)}: missing value")
                continue
            if not _NUMBER.match(s):
                low = s.lower().lstrip("+-")
                if low in ("nan", "inf", "infinity"):
                    raise LogFormatError(f"{_where(path, header[c], r)}: {s} (NaN/inf are not allowed)")
                raise LogFormatError(f"{_where(path, header[c], r)}: {s!r} is not a number")
            out[r - 1, c] = float(s)
    return out


#: Logs with at least this many rows are parsed in two halves (:func:`_fast_parse`).
PARALLEL_PARSE_ROWS = 20_000


def _parse_numbers(lines: list[str]) -> np.ndarray:
    """The comma-separated numbers of ``lines``, flat (raises as ``np.fromstring`` does)."""
    return np.fromstring(",".join(lines), dtype=float, sep=",") if lines else np.zeros(0)


def _fast_parse(body: list[str], ncol: int) -> np.ndarray | None:
    """The whole table in one ``np.fromstring`` when every row has ``ncol`` fields and every cell is
    a finite number (the usual log); ``None`` otherwise, and the careful paths below name the problem.

    A 60 s × 1 kHz HIRO III log (83 MB, 100 columns) parses in ~0.7 s this way, ~3 s through
    ``np.loadtxt`` and the text-level NaN/empty-cell checks it needs first.
    """
    from hiro.parallel import split_map

    if any(line.count(",") != ncol - 1 for line in body):
        return None
    # a long log in two halves, the second parsed on a second core (hiro.parallel): ~0.8 s of a
    # 60 s log's 1.6 s parse on this project's 2-core machine; a short one in this process
    halves = [body[:len(body) // 2], body[len(body) // 2:]] if len(body) >= PARALLEL_PARSE_ROWS else [body]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # numpy warns (not raises) on a cell it cannot read
            flat = np.concatenate(split_map(_parse_numbers, halves))
    except (ValueError, DeprecationWarning):
        return None
    if flat.size != len(body) * ncol or not np.isfinite(flat).all():
        return None  # an empty last cell, NaN or inf: the slow path says where
    return flat.reshape(len(body), ncol)


def _parse_table(path: Path, text: str) -> tuple[list[str], np.ndarray]:
    lines = text.splitlines()
    while lines and not lines[-1].strip():
        lines.pop()
    if not lines:
        raise _err(path, "empty file (expected a header row starting with t)")
    header = [h.strip() for h in lines[0].lstrip("\ufeff").split(",")]
    body = lines[1:]
    if not body:
        raise _err(path, "row 1 (line 2): no data rows")
    return header, body


def _read_sidecar(path: Path) -> dict[str, Any]:
    side = sidecar_path(path)
    if not side.is_file():
        return {}
    try:
        data = json.loads(side.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise _err(side, f"sidecar is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise _err(side, "sidecar must be a JSON object")
    fmt = data.get("format", FORMAT)
    if fmt != FORMAT:
        raise _err(side, f"key format: {fmt!r} is not {FORMAT!r}")
    return data


def _model_names(model: Any) -> tuple[set[str] | None, set[str] | None, dict[str, tuple[float, float]]]:
    """Joint names, body names and position limits of a DART skeleton (or a list of joint names)."""
    if model is None:
        return None, None, {}
    if hasattr(model, "getNumDofs"):
        joints, limits = set(), {}
        for i in range(model.getNumDofs()):
            dof = model.getDof(i)
            joints.add(dof.getName())
            lo, hi = dof.getPositionLowerLimit(), dof.getPositionUpperLimit()
            if math.isfinite(lo) and math.isfinite(hi) and hi - lo < 2 * math.pi * 10:
                limits[dof.getName()] = (lo, hi)
        bodies = {model.getBodyNode(i).getName() for i in range(model.getNumBodyNodes())}
        return joints, bodies, limits
    return set(model), None, {}


def read_log(path: str | Path, model: Any = None, *, sensors: Iterable[str] | None = None) -> Log:
    """Read and validate a ``hiro-log/1`` CSV (and its sidecar).

    ``model``: a ``dartpy`` Skeleton (or a collection of joint names); when given, every joint and
    sensor in the log must exist in it, and positions may not lie more than
    :data:`LIMIT_MARGIN` outside its joint limits. ``sensors``: extra allowed sensor names.
    Raises :class:`LogFormatError` (one line: file, column, row, problem). Never writes.
    """
    path = Path(path)
    if not path.is_file():
        raise _err(path, "no such log file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise _err(path, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    header, body = _parse_table(path, text)
    spec = _parse_header(path, header)
    required = {i for i, c in enumerate(header) if spec[c][0] in ("t", "q")}
    data = _fast_parse(body, len(header))
    joined = "\n".join(body) if data is None else ""
    low = joined.lower()  # (plain substring tests: a case-insensitive regex over 25 MB takes seconds)
    if data is None and "nan" not in low and "inf" not in low:
        empty = ",," in joined or ",\n" in joined or "\n," in joined or joined.startswith(",") or joined.endswith(",")
        filled = re.sub(r"(^|,)(?=,|$)", r"\1nan", joined, flags=re.M) if empty else joined
        try:
            data = np.loadtxt(io.StringIO(filled), delimiter=",", ndmin=2, dtype=float)
        except ValueError:
            data = None
        if data is not None and data.shape[1] != len(header):
            data = None
        if data is not None and required:
            bad = np.isnan(data[:, sorted(required)])
            if bad.any():
                data = None  # let the slow path name the first missing cell
    if data is None:
        data = _slow_parse(path, header, body, required)
    col = {c: data[:, i] for i, c in enumerate(header)}
    t = col["t"]
    dt = np.diff(t)
    if (dt <= 0).any():
        r = int(np.argmax(dt <= 0)) + 2
        raise LogFormatError(f"{_where(path, 't', r)}: time {t[r - 1]:.9g} s is not after the previous "
                             f"{t[r - 2]:.9g} s (t must be strictly increasing)")
    for c, (kind, _, _) in spec.items():
        if kind in PHYSICAL_LIMITS:
            lim, unit = PHYSICAL_LIMITS[kind]
            big = np.abs(np.nan_to_num(col[c])) > lim
            if big.any():
                r = int(np.argmax(big)) + 1
                raise LogFormatError(f"{_where(path, c, r)}: {col[c][r - 1]:.6g} cannot be physical "
                                     f"(|value| > {lim:g} {unit})")
    log = Log(t=t.copy(), path=path, sidecar=_read_sidecar(path))
    for c, (kind, name, axis) in spec.items():
        if kind in _JOINT_KINDS:
            getattr(log, kind)[name] = col[c].copy()
        elif kind in _SENSOR_KINDS:
            arr = getattr(log, kind).setdefault(name, np.full((len(t), 3), np.nan))
            arr[:, axis] = col[c]
        elif kind == "extra":
            log.extra[name] = col[c].copy()
    if model is not None:
        check_against_model(log, model, sensors=sensors)
    return log


def check_against_model(log: Log, model: Any, *, sensors: Iterable[str] | None = None) -> None:
    """Raise :class:`LogFormatError` when a joint or sensor of ``log`` is not in ``model`` (a DART
    skeleton or a collection of joint names) or a position lies far outside its joint limits."""
    path = log.path
    mjoints, mbodies, limits = _model_names(model)
    allowed_sensors = set(mbodies or ()) | set(sensors or ())
    for kind in _JOINT_KINDS:
        for name in getattr(log, kind):
            if mjoints is not None and name not in mjoints:
                raise _err(path, f"column {kind}:{name}: unknown joint {name!r} (the model has no such joint)")
    for kind in _SENSOR_KINDS:
        for name in getattr(log, kind):
            if mbodies is not None and name not in allowed_sensors:
                raise _err(path, f"column {kind}:{name}:x: unknown sensor {name!r} (the model has no link of that name)")
    for name, (lo, hi) in limits.items():
        if name in log.q:
            q = log.q[name]
            out = (q < lo - LIMIT_MARGIN) | (q > hi + LIMIT_MARGIN)
            if out.any():
                r = int(np.argmax(out)) + 1
                raise LogFormatError(f"{_where(path, 'q:' + name, r)}: {q[r - 1]:.6g} is outside the joint "
                                     f"range [{lo:.4g}, {hi:.4g}] by more than {LIMIT_MARGIN} (cannot be physical)")


def _fmt_table(cols: list[np.ndarray]) -> str:
    """CSV body with ``%.10g`` numbers and empty fields for NaN."""
    arr = np.column_stack(cols)
    buf = io.StringIO()
    np.savetxt(buf, arr, fmt="%.10g", delimiter=",")
    text = buf.getvalue()
    if np.isnan(arr).any():
        text = re.sub(r"(?<![\w.])nan(?![\w.])", "", text)
    return text


def write_log(path: str | Path, log: Log, *, force: bool = True) -> Path:
    """Write ``log`` as ``path`` (CSV) and its sidecar (same stem, ``.json``), each atomically.

    The sidecar gets ``"format": "hiro-log/1"``. ``force=False`` raises
    :class:`OutputExistsError` when ``path`` exists. Returns ``path``.
    """
    path = Path(path)
    if not force and path.exists():
        raise OutputExistsError(f"{path}: exists already (use --force to overwrite)")
    n = len(log.t)
    cols, header = [np.asarray(log.t, float)], ["t"]
    for c in log.columns()[1:]:
        parts = c.split(":")
        if parts[0] in _JOINT_KINDS:
            arr = getattr(log, parts[0])[parts[1]]
        elif parts[0] in _SENSOR_KINDS and len(parts) == 3:
            arr = getattr(log, parts[0])[parts[1]][:, _AXES.index(parts[2])]
        else:
            arr = log.extra[c]
        arr = np.asarray(arr, float)
        if arr.shape != (n,):
            raise ValueError(f"column {c} has shape {arr.shape}, expected ({n},)")
        cols.append(arr)
        header.append(c)
    text = ",".join(header) + "\n" + _fmt_table(cols)
    side = dict(log.sidecar)
    side["format"] = FORMAT
    write_atomic(path, text)
    write_atomic(sidecar_path(path), json.dumps(side, indent=2, default=_json_default) + "\n")
    return path


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")
