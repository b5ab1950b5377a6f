"""``hiro view TOOL|LOG``: meshcat visual inspection of the DART model.

* ``hiro view knife [--fingers auto|thumb,index,middle] [--ellipsoid]``: HIRO III holding the tool:
  arm, hand, fingers, tool and its contact spheres; the connected fingers highlighted (chartreuse),
  the unused ones greyed; fingertip force arrows (magenta) and the tool wrench at the tool origin
  (force spring green, moment violet); ``--ellipsoid``: the tool's translational manipulability
  ellipsoid (cyan). ``--forces hold`` (default): the minimum-norm finger forces that hold the tool
  still against gravity; ``--forces sensors``: the fingertip sensor readings after ``--settle``
  seconds of passive simulation under gravity.
* ``hiro view run.csv``: plays a ``hiro-log/1`` log back as a meshcat animation at ``--fps``
  frames per second, forces included (the model comes from the sidecar or ``--model``).

Prints the URL and serves until Ctrl-C; ``--html FILE`` writes one self-contained offline HTML
page instead (meshcat's static export). TOOL is a built-in name or a tool URDF path; a mechanism
of ``hiro mechanism`` (``seven-dof-haptic``, ``two-dof-haptic``, ``urological-5dof`` or a URDF
whose sidecar has ``[mechanism]``) is shown alone at its nominal configuration.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hiro.checks import check_positive, parse_finger_list
from hiro.errors import HiroInputError
from hiro.outputs import check_output

#: Display rate limit of a playback [frames/s] and the longest --settle [s].
MAX_FPS = 240.0
MAX_SETTLE_S = 60.0


def is_log(target: str) -> bool:
    """A log is a ``.csv`` file (a tool is a name or a ``.urdf``/``.toml`` path)."""
    return Path(target).suffix.lower() == ".csv"


def choose_fingers(tool: str, fingers: str):
    """``--fingers`` as :func:`hiro.assembly.assemble` takes it. ``auto``: the set that the
    connection analysis chooses (:func:`hiro.analyses.connect.analyse`, as ``hiro connect``);
    when it accepts none, a note on stderr and the assembly's default (thumb, index, middle on
    contact_1..3), so the tool can still be looked at."""
    if fingers != "auto":
        return fingers
    from hiro.analyses.connect import analyse

    res = analyse(tool)
    if res.chosen is None:
        print("hiro view: the connection analysis accepts no finger set for this tool "
              "(see `hiro connect`); showing thumb, index, middle", file=sys.stderr)
        return None
    return dict(res.chosen.assignment)


def view_tool(args: argparse.Namespace) -> int:
    from hiro.assembly import assemble
    from hiro.viewer import inspect_assembly, show_assembly

    from hiro.viewer.inspection import hold_forces

    if not args.settle >= 0 or args.settle > MAX_SETTLE_S:
        raise HiroInputError(f"--settle must be in [0, {MAX_SETTLE_S:g}] s, got {args.settle}")
    if args.force_scale is not None:
        check_positive(args.force_scale, "--force-scale", unit="m/N")
    if args.fingers != "auto":
        parse_finger_list(args.fingers)
    asm = assemble(args.target, choose_fingers(args.target, args.fingers))
    if args.forces == "hold":
        ins = inspect_assembly(asm, f_C=hold_forces(asm), ellipsoid=args.ellipsoid, force_scale=args.force_scale)
    else:
        asm.step(int(round(args.settle / asm.world.getTimeStep())))
        ins = inspect_assembly(asm, ellipsoid=args.ellipsoid, force_scale=args.force_scale)
    print(f"fingers: {', '.join(f'{f}->{c}' for f, c in asm.pairs)}; loop error {asm.loop_error() * 1e3:.3f} mm")
    for k, v in ins.numbers.items():
        print(f"  {k}: {v}")
    sys.stdout.flush()
    result = show_assembly(asm, inspection=ins, html=args.html, block=True, out=sys.stdout, force=args.force)
    if args.html:
        print(f"wrote {result}")
    return 0


def view_log(args: argparse.Namespace) -> int:
    from hiro.viewer import load_log, log_animation, show_log

    check_positive(args.fps, "--fps", maximum=MAX_FPS, unit="frames/s")
    log, model = load_log(args.target, args.model)
    pb = log_animation(log, model, fps=args.fps)
    print("playback: " + ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in pb.info.items()))
    sys.stdout.flush()
    result = show_log(pb, html=args.html, out=sys.stdout, force=args.force)
    if args.html:
        print(f"wrote {result}")
    return 0


def is_mechanism(target: str) -> bool:
    """A built-in mechanism name (``hiro mechanism``) or a URDF whose sidecar has ``[mechanism]``."""
    from hiro.mechanism import BUILTIN

    if target in BUILTIN:
        return True
    side = Path(target).with_suffix(".toml")
    if Path(target).suffix.lower() not in (".urdf", ".toml") or not side.is_file():
        return False
    text = side.read_text(encoding="utf-8", errors="replace")
    return text.startswith("[mechanism]") or "\n[mechanism]" in text


def view_mechanism(args: argparse.Namespace) -> int:
    """A mechanism of ``hiro mechanism`` at its nominal configuration, loops closed: every visual of
    its DART skeleton (the scene is read from the DART world, as for the tools)."""
    from hiro.mechanism import build
    from hiro.viewer import Scene
    from hiro.viewer.publish import publish

    mech = build(args.target)
    print(f"{mech.spec.name}: {len(mech.dofs)} DOFs, {len(mech.spec.loops)} loop closure(s), "
          f"loop error {float(abs(mech.loop_residual()).max(initial=0.0)) * 1e3:.3g} mm")
    sys.stdout.flush()
    scene = Scene(mech.world, root="mechanism")
    result = publish(scene.draw, html=args.html, block=True, out=sys.stdout)
    if args.html:
        print(f"wrote {result}")
    return 0


def _run(args: argparse.Namespace) -> int:
    if args.html is not None:
        check_output(args.html, "--html", force=args.force, suffixes=(".html", ".htm"))
    if is_log(args.target):
        return view_log(args)
    return view_mechanism(args) if is_mechanism(args.target) else view_tool(args)


def register(sub) -> None:
    p = sub.add_parser("view", help="meshcat view of a tool held by HIRO III, or playback of a log",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("target", metavar="TOOL|LOG", help="built-in tool (knife, tweezers), tool .urdf, log .csv, or a mechanism of hiro mechanism")
    p.add_argument("--fingers", default="auto",
                   help="auto (default) or a comma list in contact order, e.g. thumb,index,middle")
    p.add_argument("--ellipsoid", action="store_true", help="draw the tool's manipulability ellipsoid")
    p.add_argument("--forces", choices=("hold", "sensors"), default="hold",
                   help="hold: min-norm finger forces holding the tool against gravity (default); "
                        "sensors: fingertip sensor readings after --settle s of passive simulation")
    p.add_argument("--settle", type=float, default=0.3, metavar="S",
                   help="with --forces sensors: seconds of passive simulation first (default 0.3)")
    p.add_argument("--force-scale", type=float, default=None, metavar="M_PER_N",
                   help="arrow length per newton [m/N] (default: longest arrow 8 cm)")
    p.add_argument("--model", default=None, help="log playback: model to play on (overrides the sidecar)")
    p.add_argument("--fps", type=float, default=30.0,
                   help=f"log playback: display frames per second (default 30, at most {MAX_FPS:g})")
    p.add_argument("--html", default=None, metavar="FILE", help="write a self-contained offline HTML page instead of serving")
    p.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    p.set_defaults(func=_run)
