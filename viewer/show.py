"""The two things ``hiro view`` shows, as functions the command line, ``hiro connect --view`` and
the tests call: :func:`show_assembly` (a tool held by the chosen fingers, with forces) and
:func:`show_log` (a log played back). Both serve until Ctrl-C, or write one offline HTML file
(``html=``), or with ``block=False`` return the running server; see :mod:`hiro.viewer.publish`.
"""

from __future__ import annotations

from pathlib import Path

from .inspection import Inspection, draw_inspection, inspect_assembly
from .playback import DISPLAY_FPS, Model, Playback, draw_playback, log_animation, model_for, read_sidecar
from .publish import publish


def show_assembly(asm, forces=None, *, f_C=None, wrench=None, ellipsoid: bool = False,
                  html: str | Path | None = None, block: bool = True, out=None,
                  force_scale: float | None = None, inspection: Inspection | None = None, force: bool = False):
    """Show an :class:`hiro.assembly.Assembly`: arm, hand, fingers, tool and contact spheres;
    connected fingers highlighted, unused ones greyed; fingertip force arrows (magenta), the
    tool-wrench force (spring green) and moment (violet) at the tool origin; optionally the tool's
    manipulability ellipsoid (cyan).

    ``forces``: ``<finger>_sensor -> (3,)`` [N] in the sensor frame (default
    ``asm.sensor_forces()``), or ``f_C`` (3n,) [N] in Σ_b in ``asm.pairs`` order (what the
    connection analysis computes). ``wrench``: ``col[F_tool, τ_tool]`` in Σ_b (default
    ``D_toolᵀ f_C``). ``html``: write the static page there and return its path. Otherwise serve;
    ``block=True`` returns after Ctrl-C, ``block=False`` returns the running
    :class:`~hiro.viewer.server.MeshcatServer` (call ``close()``).
    ``inspection``: draw this :class:`~hiro.viewer.inspection.Inspection` (from
    :func:`~hiro.viewer.inspection.inspect_assembly`, e.g. to print its numbers first) instead
    of computing one from the other arguments. ``force``: replace an existing ``html`` file.
    """
    ins = inspection or inspect_assembly(asm, forces, f_C=f_C, wrench=wrench, ellipsoid=ellipsoid,
                                         force_scale=force_scale)
    return publish(lambda vis: draw_inspection(vis, asm.world, ins), html=html, block=block, out=out, force=force)


def show_connection(tool, assignment, *, html: str | Path | None = None, block: bool = True,
                    ellipsoid: bool = False, out=None, force: bool = False):
    """Show a finger set chosen for ``tool`` (what ``hiro connect TOOL --view`` calls):
    ``assignment`` finger -> contact (e.g. ``ConnectResult.chosen.assignment``), the tool at its
    nominal pose, with the minimum-norm finger forces that hold it against gravity
    (:func:`~hiro.viewer.inspection.hold_forces`). Returns as :func:`show_assembly`."""
    from hiro.assembly import assemble

    from .inspection import hold_forces

    asm = assemble(tool, dict(assignment))
    return show_assembly(asm, f_C=hold_forces(asm), ellipsoid=ellipsoid, html=html, block=block, out=out,
                         force=force)


def load_log(path: str | Path, model: str | None = None) -> tuple[object, Model]:
    """Read a log and build the model it names (``model`` overrides the sidecar's ``model``).
    Raises :class:`hiro.errors.HiroInputError` (one line) for a bad file or unknown model."""
    from hiro.errors import HiroInputError
    from hiro.logfile import read_log

    path = Path(path)
    if not path.is_file():
        raise HiroInputError(f"{path}: no such log file")
    side = read_sidecar(path)
    log = read_log(path)
    mdl = model_for(model or side.get("model"), fingers=side.get("fingers"), log_path=path)
    return log, mdl


def show_log(path_or_playback, *, model: str | None = None, fps: float = DISPLAY_FPS,
             html: str | Path | None = None, block: bool = True, out=None, force: bool = False):
    """Play a ``hiro-log/1`` log back on its model, thinned to ``fps`` frames per second,
    fingertip forces (and the tool wrench) included. ``path_or_playback``: the log's path, or a
    :class:`~hiro.viewer.playback.Playback` made by :func:`log_animation` (e.g. to print its
    ``info`` first). ``html``/``block`` as in :func:`show_assembly`."""
    pb = path_or_playback
    if not isinstance(pb, Playback):
        log, mdl = load_log(pb, model)
        pb = log_animation(log, mdl, fps=fps)
    return publish(lambda vis: draw_playback(vis, pb), html=html, block=block, out=out, force=force)
