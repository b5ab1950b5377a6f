"""``hiro design TOOL --contacts SPEC``: where the contact spheres should sit on the tool, jointly with
its pose, so that HIRO displays the wrench set with the smallest fingertip forces.

SPEC (TOML) gives each movable sphere an admissible box or segment in its parent link's frame:

    [contacts.contact_1]
    box_mm = [20, 20, 20]                      # box edges centred on the current centre
    [contacts.contact_2]
    lower_mm = [-40, -25, 0]                   # or an explicit box
    upper_mm = [-20, -5, 10]
    [contacts.contact_3]
    segment_mm = [[-10, 25, 0], [10, 25, 0]]   # or a segment

``--wrenches FILE`` (TOML: ``frame = "tool"|"base"``, ``weight = true``, ``[[wrench]] name, force
[N], moment [N m]``); default: unit forces and unit moments (1 N cm) along each tool axis, both
signs, and the tool's weight. The design keeps the minimum finger count, reaches the whole working
region and is not singular anywhere in it; it is judged with the set ``hiro connect`` chooses.
Baseline (the tool as given) and design are printed side by side; ``--out NEW.urdf`` writes the
new URDF and its sidecar ``NEW.toml`` (new files; existing ones only with ``--force``) and the
fingertip-force plot ``NEW.forces.png`` (or ``--plot FILE.png``).

Candidate evaluations run on Dask (``--workers``, ``--scheduler``); the same seed gives the same
design whatever the number of workers. Exit codes: 0 a design passed the check; 1 none did (the
baseline is reported); 2 bad input.
"""

from __future__ import annotations

from pathlib import Path


def _run(args) -> int:
    from hiro.checks import check_seed

    check_seed(args.seed)  # before any work (numpy refuses a negative seed with a traceback)
    from hiro.analyses.design import design, format_design, load_spec, load_wrenches, plot_forces
    from hiro.analyses.search import open_client
    from hiro.analyses.toolwrite import check_output, sidecar_with_pose, urdf_with_contacts
    from hiro.atomic import write_atomic
    from hiro.commands.place import check_fingers
    from hiro.progress import Progress
    from hiro.tooldesc import load_tool

    spec = load_tool(args.tool)
    fingers = check_fingers(args.fingers)
    # validate the inputs and the outputs before any work
    from hiro.analyses.connect import Evaluator
    load_spec(args.contacts, spec.contacts, {c: v for c, v in Evaluator(spec).nominal_contacts.items()})
    if args.wrenches:
        load_wrenches(args.wrenches)
    outs = {}
    inputs = [spec.urdf, spec.sidecar]
    if args.out:
        u = check_output(args.out, args.force, "--out", inputs, suffixes=(".urdf",))
        outs["urdf"] = u
        outs["sidecar"] = check_output(u.with_suffix(".toml"), args.force, "--out (sidecar)", inputs)
        outs["plot"] = u.with_name(u.stem + ".forces.png")
    if args.plot:
        outs["plot"] = Path(args.plot)
    if "plot" in outs:
        check_output(outs["plot"], args.force, "--plot", inputs, suffixes=(".png",))
    with open_client(args.scheduler, args.workers, processes=not args.threads) as client:
        res = design(spec, args.contacts, client=client, wrenches_file=args.wrenches, fingers=fingers,
                     seed=args.seed, poses=args.poses, check_poses=args.check_poses, popsize=args.popsize,
                     iterations=args.iterations, span_mm=args.span_mm, rot_span_deg=args.rot_span_deg,
                     min_pi=args.min_pi,
                     progress=Progress(f"design {spec.name}", enabled=True if args.progress else None))
    ok = res.design["verdict"] == "ok"
    written = []
    if ok and "urdf" in outs:
        b, d = res.baseline["max_fingertip_force"], res.design["max_fingertip_force"]
        note = (f"designed by `hiro design` (seed {args.seed}) from {spec.urdf.name}: contact spheres moved; "
                f"largest fingertip force over the wrench set {b:.4f} N -> {d:.4f} N")
        urdf_text = urdf_with_contacts(spec.urdf.read_text(encoding="utf-8"), res.positions, note)
        side_text = sidecar_with_pose(spec.sidecar.read_text(encoding="utf-8"), res.T,
                                      f"pose found jointly with the spheres by `hiro design` (seed {args.seed})")
        written.append(str(write_atomic(outs["urdf"], urdf_text)))
        written.append(str(write_atomic(outs["sidecar"], side_text)))
    if ok and "plot" in outs:
        written.append(str(write_atomic(outs["plot"], plot_forces(res, outs["plot"]))))
    from hiro.commands.place import report

    return report(args, res, format_design(res), written, outs, ok, "nothing written: no design passed the check")


def register(sub) -> None:
    from hiro.commands.place import add_cluster_arguments

    p = sub.add_parser("design", help="place the tool's contact spheres for force transmission (parallel on Dask)",
                       description=__doc__, formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    p.add_argument("tool", help="built-in tool (knife, tweezers) or a tool .urdf path with its sidecar")
    p.add_argument("--contacts", required=True, metavar="SPEC", help="TOML: admissible box or segment per contact")
    p.add_argument("--wrenches", default=None, metavar="FILE", help="TOML wrench set (default: unit forces, "
                   "unit moments, the weight)")
    p.add_argument("--fingers", default=None, help="restrict the finger pool, e.g. thumb,index,middle,ring")
    p.add_argument("--out", default=None, metavar="NEW.urdf", help="write the designed URDF, NEW.toml and NEW.forces.png")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="fingertip-force plot (baseline vs design)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--seed", type=int, default=0, help="seed of the search and of the region draws (default 0)")
    p.add_argument("--poses", type=int, default=12, help="region poses per candidate during the search (default 12)")
    p.add_argument("--check-poses", type=int, default=200, help="region poses of the final check (default 200)")
    p.add_argument("--popsize", type=int, default=24, help="population size (default 24)")
    p.add_argument("--iterations", type=int, default=15, help="generations (default 15)")
    p.add_argument("--span-mm", type=float, default=20.0, help="pose position bounds, ± mm (default 20)")
    p.add_argument("--rot-span-deg", type=float, default=30.0, help="pose rotation bounds, ± deg (default 30)")
    p.add_argument("--min-pi", type=float, default=None,
                   help="also require the worst-case PI over the region to stay >= this (default: no floor)")
    p.add_argument("--json", action="store_true", help="print one JSON object (format hiro-design/1)")
    add_cluster_arguments(p)
    p.set_defaults(func=_run)
