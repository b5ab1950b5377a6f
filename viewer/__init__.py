"""meshcat visual inspection of the DART model (``hiro view``).

The scene is built from the DART world itself (skeletons -> body nodes -> visual shape nodes),
never from a second description. Public API:

* :func:`show_assembly` — a tool held by the chosen fingers, with force arrows (static view);
  :func:`show_connection` — the same for a connection-analysis choice (``hiro connect --view``);
* :func:`show_log` — a ``hiro-log/1`` log played back as a meshcat animation;
* :class:`Scene` — the model's shapes as meshcat objects; :class:`MeshcatServer` — the server
  subprocess that is always cleaned up; :class:`Browser` — headless Chromium for checks.
"""

from .browser import Browser, unavailable_reason
from .inspection import Inspection, draw_inspection, inspect_assembly
from .playback import LogModelMismatchError, log_animation
from .scene import Scene
from .server import MeshcatServer
from .show import load_log, show_assembly, show_connection, show_log

__all__ = ["Browser", "unavailable_reason", "Inspection", "draw_inspection", "inspect_assembly",
           "LogModelMismatchError", "log_animation", "Scene", "MeshcatServer", "load_log",
           "show_assembly", "show_connection", "show_log"]
