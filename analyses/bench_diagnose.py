"""``hiro bench diagnose``: hidden-effect hit rate, false positives on clean logs, speed on a long log.

* ``--draws N`` (default 100) cases from :func:`hiro.analyses.diagnosis.hidden.draw` with seeds
  ``start .. start+N-1``: one or two hidden effects each; a *hit* is the diagnosis naming exactly
  the hidden (effect, place) set; ``found`` counts cases where every hidden effect was named
  (extra causes allowed).
* ``--clean N`` (default 20) clean noisy logs: a *false positive* is any cause named.
* ``--long S`` (default 60): a HIRO III log of S seconds at 1 kHz, 21 joints, 5 sensors, with a
  hidden effect, written to CSV and diagnosed from the file (read + diagnose wall time, the median
  of :data:`LONG_REPEATS` runs).
* the BAM free swings (the two drop logs carried in ``hiro/analyses/data/bam-xl330``): held-out reduction
  (fit on one lift-and-drop log, held out on the other) and the fitted values.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

#: Timed runs of the long log's diagnosis (the median is the figure).
LONG_REPEATS = 3

DESCRIPTION = "hidden-effect hit rate over N draws, false positives on clean logs, time of a 60 s log"


def add_arguments(p) -> None:
    p.add_argument("--draws", type=int, default=100, help="hidden-effect draws (default 100)")
    p.add_argument("--clean", type=int, default=20, help="clean logs for the false-positive rate (default 20)")
    p.add_argument("--start", type=int, default=1000, help="first seed (default 1000)")
    p.add_argument("--duration", type=float, default=6.0, help="log duration of a draw [s] (default 6)")
    p.add_argument("--long", type=float, default=60.0, help="duration of the timed 1 kHz HIRO log [s] (default 60)")
    p.add_argument("--adversarial", type=int, default=0, metavar="N",
                   help="also N draws of the adversarial generator (perturbed plant, coloured quantised noise, "
                        "effects outside the vocabulary) and N//5 clean adversarial logs")
    p.add_argument("--seed", type=int, default=None,
                   help="first adversarial seed (default: random, printed)")
    p.add_argument("--quiet", action="store_true", help="no per-draw lines on stderr")


def bam_free_swings(tmp: Path) -> dict:
    """Diagnose the two lift-and-drop free swings (each held out against the other)."""
    from hiro.analyses.bam import drop_logs, import_bam
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.logfile import write_log

    drops = []
    for f in drop_logs():
        p = tmp / f"{f.stem}.csv"
        write_log(p, import_bam(f))
        drops.append(p)
    out = {}
    for a, b in ((drops[0], drops[1]), (drops[1], drops[0])):
        dg = diagnose(a, heldout=b)
        key = f"bam fit {a.stem} held-out {b.stem}"
        out[f"{key}: held-out reduction"] = dg.gain["reduction"]
        def value(c, k, v):
            se = c.std_error.get(k)
            return f"{k}={v:.4g}" + (f"±{se:.2g}" if se is not None else "")

        out[f"{key}: causes"] = ", ".join(f"{c.effect}({', '.join(value(c, k, v) for k, v in c.params.items())})"
                                          for c in dg.causes)
    return out


def adversarial(n: int, start: int, duration: float, say) -> dict:
    """Hit rates on the adversarial generator (:mod:`hiro.analyses.diagnosis.adversarial`)."""
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.diagnosis.adversarial import draw_adversarial, score_adversarial

    exact = family = n_in = n_out = out_ok = fp = 0
    for i in range(n):
        case = draw_adversarial(start + i, duration=duration)
        dg = diagnose(case.log, keep_series=False)
        sc = score_adversarial(case, dg)
        exact += sc["exact"]
        family += sc["family"]
        if sc["outside"]:
            n_out += 1
            out_ok += sc["outside_ok"]
        else:
            n_in += 1
        say(f"  adversarial {i + 1}/{n} seed {start + i} {case.setup}: hidden {sc['hidden']} named {sc['named']} "
            f"unexplained {sc['unexplained']} {'EXACT' if sc['exact'] else ('FAMILY' if sc['family'] else 'MISS')}")
    n_clean = max(1, n // 5)
    for i in range(n_clean):
        case = draw_adversarial(start + 500_000 + i, duration=duration, clean=True)
        dg = diagnose(case.log, keep_series=False)
        bad = bool(dg.causes) or bool(dg.unexplained)
        fp += bad
        say(f"  adversarial clean {i + 1}/{n_clean} seed {start + 500_000 + i} {case.setup}: named "
            f"{sorted(dg.names()) or 'nothing'}, unexplained {[u['where'] for u in dg.unexplained] or 'none'}")
    return {"adversarial seed": start, "adversarial draws": n, "adversarial exact": f"{exact}/{n}",
            "adversarial family+place": f"{family}/{n}",
            "adversarial outside the vocabulary reported unexplained": f"{out_ok}/{n_out}",
            "adversarial clean logs (coloured, quantised noise) with a cause or unexplained": f"{fp}/{n_clean}"}


def run(args) -> dict:
    from hiro.analyses.diagnosis.core import diagnose
    from hiro.analyses.diagnosis.hidden import draw, score
    from hiro.logfile import write_log

    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    adv = {}
    if args.adversarial > 0:
        import random

        seed = args.seed if args.seed is not None else random.randrange(1, 10**6)
        say(f"  adversarial seed {seed} (repeat with --seed {seed})")
        adv = adversarial(args.adversarial, seed, args.duration, say)
    hits = found = 0
    per_setup: dict[str, list[int]] = {}
    t_diag = []
    for i in range(args.draws):
        seed = args.start + i
        case = draw(seed, duration=args.duration)
        t0 = time.perf_counter()
        dg = diagnose(case.log)
        t_diag.append(time.perf_counter() - t0)
        sc = score(case, dg.names())
        hits += sc["hit"]
        found += sc["found"]
        per_setup.setdefault(case.setup, [0, 0])
        per_setup[case.setup][0] += sc["hit"]
        per_setup[case.setup][1] += 1
        say(f"  draw {i + 1}/{args.draws} seed {seed} {case.setup}: hidden "
            f"{[(h.effect, h.where) for h in case.hidden]} named {sorted(dg.names())} "
            f"{'HIT' if sc['hit'] else 'MISS'} (gain {dg.gain['reduction']:.2f})")
    fp = 0
    for i in range(args.clean):
        seed = args.start + 100_000 + i
        case = draw(seed, duration=args.duration, clean=True)
        dg = diagnose(case.log)
        fp += bool(dg.causes)
        say(f"  clean {i + 1}/{args.clean} seed {seed} {case.setup}: named {sorted(dg.names()) or 'nothing'}")
    result = {"draws": args.draws, "hit rate": hits / max(1, args.draws),
              "found rate (extra causes allowed)": found / max(1, args.draws)}
    for setup, (h, n) in sorted(per_setup.items()):
        result[f"hit rate {setup}"] = f"{h}/{n}"
    result["clean logs"] = args.clean
    result["false-positive rate"] = fp / max(1, args.clean)
    if t_diag:
        result["median diagnose time per draw [s]"] = sorted(t_diag)[len(t_diag) // 2]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.long > 0:
            say(f"  simulating a {args.long:g} s HIRO III log at 1 kHz")
            case = draw(args.start + 200_000, duration=args.long, setups=("hiro3",), n_effects=1)
            p = tmp / "long.csv"
            write_log(p, case.log)
            times = []
            for _ in range(LONG_REPEATS):  # read + diagnose from the file, the median of a few runs
                t0 = time.perf_counter()
                dg = diagnose(p)
                times.append(time.perf_counter() - t0)
            key = f"{args.long:g} s 1 kHz {len(case.log.joints)}-joint log: diagnose time [s]"
            result[f"{key} (median of {LONG_REPEATS})"] = sorted(times)[len(times) // 2]
            result[f"{key} (each run)"] = ", ".join(f"{x:.2f}" for x in times)
            result["long log: hidden / named"] = (f"{[(h.effect, h.where) for h in case.hidden]} / {sorted(dg.names())}")
        result.update(bam_free_swings(tmp))
    result.update(adv)
    return result
