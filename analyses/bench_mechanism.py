"""Benchmark of ``hiro mechanism seven-dof-haptic workspace``: the 7-DOF device's reachable
workspace (intersection of the two halves over Table 1's ranges) at the converged voxel size,
its convergence check at half the voxel, and the assumptions table. Forward kinematics is DART's:
each joint's relative transform read once per grid value, the point carried through them in
numpy batches (checked against DART's getWorldTransform every run)."""

from __future__ import annotations

import statistics
import time

DESCRIPTION = "7-DOF haptic device workspace at the converged voxel (target < 30 s), its check at half the voxel, the assumptions table"


def add_arguments(p) -> None:
    p.add_argument("--repeat", type=int, default=5, help="runs of the workspace at the converged voxel")
    p.add_argument("--voxel", type=float, default=0.008, help="voxel edge [m] (default: the sidecar's converged 0.008)")


def run(args) -> dict:
    from hiro.analyses.mech_assumptions import assumptions_table
    from hiro.analyses.mech_workspace import workspace
    from hiro.mechanism import build

    t0 = time.perf_counter()
    m = build("seven-dof-haptic", constraints=False)
    t_build = time.perf_counter() - t0
    times, w = [], None
    for _ in range(max(1, args.repeat)):
        t = time.perf_counter()
        w = workspace(m, args.voxel)
        times.append(time.perf_counter() - t)
    t = time.perf_counter()
    fine = workspace(m, args.voxel / 2)
    t_fine = time.perf_counter() - t
    t = time.perf_counter()
    assumptions_table(args.voxel)
    t_table = time.perf_counter() - t
    return {"voxel_m": args.voxel, "volume_m3": w.volume, "extent_m": [round(x, 4) for x in w.extent.tolist()],
            "samples": sum(w.samples.values()), "build_s": t_build,
            "workspace_median_s": statistics.median(times), "workspace_runs": len(times),
            "half_voxel_volume_m3": fine.volume, "half_voxel_s": t_fine,
            "convergence_change": abs(fine.volume - w.volume) / fine.volume,
            "assumptions_table_s": t_table, "target_s": 30.0}
