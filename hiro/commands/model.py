"""``hiro model [TOOL] [--fingers thumb,index,middle] [--json]``: the assembled set-up."""

from __future__ import annotations

import json


def _run(args) -> int:
    from hiro.checks import parse_finger_list
    from hiro.summary import format_summary, summarize

    tool = None if args.tool in ("none", "hiro") else args.tool
    s = summarize(tool, parse_finger_list(args.fingers))
    print(json.dumps(s, indent=2) if args.json else format_summary(s))
    return 0


def register(sub) -> None:
    p = sub.add_parser("model", help="summary of HIRO III with a tool: DOFs, joints, contacts, loop error",
                       description="Assemble HIRO III with a tool (IK, ball-joint loop closures) and summarise it.")
    p.add_argument("tool", nargs="?", default="knife",
                   help="built-in tool (knife, tweezers), a tool .urdf path, or 'none' for HIRO alone")
    p.add_argument("--fingers", default=None,
                   help="comma-separated fingers, taken in contact order (default thumb,index,middle)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)
