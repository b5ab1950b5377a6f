"""The diagnosis of measured data (``hiro diagnose``), one concept per module:

==========================  ===========================================================================
:mod:`.replay`              the log against the DART model: inverse dynamics, forward simulation, sensors
:mod:`.corrections`         the explicit corrections an extended model makes (what the replay reads)
:mod:`.effects`             the candidate-effect library, one module per effect on an abstract base
:mod:`.noise`               effective sample size of coloured noise
:mod:`.core`                selection of the causes (:func:`diagnose`), the extended model, the gain
:mod:`.output_error`        selection on the forward-simulation error for passive logs
:mod:`.verdicts`            ``unexplained`` and ``ambiguous``, and the experiment that separates two causes
:mod:`.baseline`            published parameters (BAM M1) scored on the same held-out rows
:mod:`.report`              summary text, PNGs and JSON
:mod:`.hidden`              the hidden-effect generator (plant = model, white noise)
:mod:`.adversarial`         the adversarial generator (perturbed plant, coloured quantised noise, outside effects)
==========================  ===========================================================================
"""

from hiro.analyses.diagnosis.core import Cause, Diagnosis, diagnose  # noqa: F401
