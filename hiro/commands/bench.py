"""``hiro bench NAME``: the speed benchmarks (never timed tests).

Each benchmark is a module ``hiro.analyses.bench_<name>`` with a one-line ``DESCRIPTION``, an
optional ``add_arguments(parser)`` and ``run(args) -> dict`` returning the figures it measured
(medians, rates); the command prints them as a table or, with ``--json``, as one JSON object.
``hiro bench all`` runs every benchmark with its defaults.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil


def _benchmarks() -> dict[str, object]:
    import hiro.analyses

    out = {}
    for info in pkgutil.iter_modules(hiro.analyses.__path__):
        if info.name.startswith("bench_"):
            out[info.name[len("bench_"):]] = importlib.import_module(f"hiro.analyses.{info.name}")
    return dict(sorted(out.items()))


def _print(name: str, result: dict) -> None:
    print(f"== bench {name}")
    width = max((len(k) for k in result), default=0)
    for key, val in result.items():
        if isinstance(val, float):
            val = f"{val:.6g}"
        print(f"  {key:<{width}}  {val}")


#: Numeric benchmark options that must be > 0 (the others must be >= 0), with their maxima.
_POSITIVE = {"repeat": 1000, "ticks": 10_000_000, "duration": 600.0, "poses": None, "fps": None, "draws": None}
_MAXIMA = {"long": 600.0, "clean": None}


def check_options(args: argparse.Namespace) -> None:
    """Every numeric option of a benchmark is a finite number >= 0 (> 0 for counts, durations and
    rates) and within its maximum; else :class:`HiroInputError` naming the option."""
    import math

    from hiro.errors import HiroInputError

    for name, v in vars(args).items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        opt = "--" + name.replace("_", "-")
        if not math.isfinite(v) or v < 0 or (name in _POSITIVE and v <= 0):
            raise HiroInputError(f"{opt} must be a number {'> 0' if name in _POSITIVE else '>= 0'}, got {v}")
        top = _POSITIVE.get(name, _MAXIMA.get(name))
        if top is not None and v > top:
            raise HiroInputError(f"{opt} must be at most {top:g}, got {v:g}")


def _run(args: argparse.Namespace) -> int:
    check_options(args)
    benches = _benchmarks()
    names = list(benches) if args.bench == "all" else [args.bench]
    results = {}
    for name in names:
        mod = benches[name]
        sub_args = args
        if args.bench == "all":
            p = argparse.ArgumentParser()
            if hasattr(mod, "add_arguments"):
                mod.add_arguments(p)
            sub_args = p.parse_args([])
        results[name] = mod.run(sub_args)
        if not args.json:
            _print(name, results[name])
    if args.json:
        print(json.dumps(results if len(names) > 1 else results[names[0]], indent=2, default=float))
    return 0


def register(sub) -> None:
    p = sub.add_parser("bench", help="speed benchmarks: prints the measured figures",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    bsub = p.add_subparsers(dest="bench", metavar="NAME", required=True)
    for name, mod in _benchmarks().items():
        bp = bsub.add_parser(name, help=getattr(mod, "DESCRIPTION", ""))
        if hasattr(mod, "add_arguments"):
            mod.add_arguments(bp)
        bp.add_argument("--json", action="store_true", help="print one JSON object")
        bp.set_defaults(func=_run)
    ap = bsub.add_parser("all", help="every benchmark with its defaults")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.set_defaults(func=_run)
