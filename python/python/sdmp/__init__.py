"""sdmp: Stylistic Dynamic Movement Primitives (Matsubara, Hyon, Morimoto), numpy in and out.

One primitive learned from many demonstrations, whose *style* ``s`` (J numbers) is set
independently of the goal and the time scale:

>>> import sdmp
>>> model = sdmp.learn(sdmp.load_demos("examples/demos/swing"))   # doctest: +SKIP
>>> model.styles.shape                                             # doctest: +SKIP
(15, 3)

Everything computes in the Rust library ``sdmp`` (the same code as the ``sdmp-sweep`` CLI):
``learn`` / ``Model.load`` give the CLI's model JSON, ``sweep`` with the same seed the CLI's
best style, ``StyleMap`` the CLI's style map (``sdmp-sweep map`` / ``--map``),
``learn(demos, rhythmic=True)`` / ``RhythmicModel.load`` the CLI's rhythmic model
(``sdmp-sweep learn --rhythmic``; ``rollout`` with a period and cycles, or style and
period keyframes and a style filter, ``infer_style``
giving style, period and phase). Bad input raises ``ValueError`` with the CLI's message, unreadable files
``OSError``.
"""

from ._sdmp import (
    Arm,
    Demos,
    Model,
    RhythmicModel,
    Rollout,
    StyleMap,
    __version__,
    learn,
    load_demos,
    sweep,
)

__all__ = [
    "Arm",
    "Demos",
    "Model",
    "RhythmicModel",
    "Rollout",
    "StyleMap",
    "__version__",
    "learn",
    "load_demos",
    "sweep",
]
