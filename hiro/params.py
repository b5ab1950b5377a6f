"""The parameter file: every number of the HIRO III model with its provenance.

``params/hiro3.toml`` holds each number as ``{value, unit, source, note}``. ``source`` is one of
:data:`SOURCES`; ``assumed`` marks a placeholder chosen for software, never a published value
(HIRO III's Table I and II were not recovered, see the spec §1.4).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from hiro.errors import HiroInputError

SOURCES = ("seed", "abs-HIRO3", "derived", "reconstructed", "recollection", "assumed", "fitted", "published")


@dataclass(frozen=True)
class Param:
    """One number (or array) with its unit and provenance."""

    value: Any
    unit: str
    source: str
    note: str = ""

    @property
    def is_placeholder(self) -> bool:
        return self.source in ("assumed",)


def params_dir() -> Path:
    """The folder of the shipped parameter files (``params/`` in the repository)."""
    return Path(str(resources.files("hiro.parameter_files")))


def _walk(table: dict, prefix: str, out: dict[str, Any], path: Path) -> None:
    for key, val in table.items():
        name = f"{prefix}{key}"
        if isinstance(val, dict) and "value" in val:
            src = val.get("source")
            if src not in SOURCES:
                raise HiroInputError(f"{path}: {name} has source {src!r}; use one of {', '.join(SOURCES)}")
            out[name] = Param(val["value"], str(val.get("unit", "")), src, str(val.get("note", "")))
        elif isinstance(val, dict):
            _walk(val, f"{name}.", out, path)
        else:
            out[name] = val


def read_toml(path: str | Path, *, error: type[HiroInputError] = HiroInputError, label: str | None = None,
              missing: str = "no such file") -> dict:
    """The TOML file at ``path`` as a dict; a missing file, bytes that are not UTF-8 or text that is
    not TOML raise ``error`` with one line naming it (``label``, default the path)."""
    name = label if label is not None else str(path)
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{name}: {missing}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise error(f"{name}: not valid TOML ({exc})") from None


def load_params(path: str | Path | None = None) -> dict[str, Any]:
    """Load a parameter file into a flat dict ``"section.key" -> Param`` (plain values stay plain).

    Raises :class:`HiroInputError` naming the file when it is missing, not TOML, or a number lacks
    a known provenance tag.
    """
    path = Path(path) if path is not None else params_dir() / "hiro3.toml"
    data = read_toml(path, missing="no such parameter file")
    out: dict[str, Any] = {}
    _walk(data, "", out, path)
    return out


def value(params: dict[str, Any], key: str) -> Any:
    """The bare value of ``key`` (``Param.value`` or a plain entry)."""
    try:
        p = params[key]
    except KeyError:
        raise HiroInputError(f"parameter file has no {key}") from None
    return p.value if isinstance(p, Param) else p


def placeholders(params: dict[str, Any]) -> list[str]:
    """Names of the parameters that are placeholders (``source = "assumed"``)."""
    return sorted(k for k, p in params.items() if isinstance(p, Param) and p.is_placeholder)
