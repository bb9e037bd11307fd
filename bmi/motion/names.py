"""Names that params may use, checked where the params are loaded (``bmi.config``).

``DATASET_MOTIONS``: the FLD dataset's 13 motions in the paper's order
(``bmi.data.fetch.MOTIONS``, the keys of its ``PINNED``; the synthetic dataset uses the
same names). ``DEEPMIMIC_CLIPS``: the humanoid3d clips ``bmi.retarget.fetch`` pins (its
``CLIPS``). Here, apart from the fetch modules, so that loading params imports no
download code.
"""

from __future__ import annotations

DATASET_MOTIONS: tuple[str, ...] = (
    "run", "jog", "step_fast", "jump", "spinkick", "back", "side_left", "jog_slow",
    "side_right", "crossover", "kick", "stride", "step")
DEEPMIMIC_CLIPS: tuple[str, ...] = (
    "run", "jog", "jump", "kick", "spinkick", "backflip", "cartwheel")
