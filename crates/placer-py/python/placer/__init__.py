"""placer: where an object can go in a room.

Given a partial room and an object ("nightstand"), placer writes a small
program in a placement DSL, runs it, and returns every plausible spot and
orientation as a NumPy mask. Everything runs in this process with the model
that ships inside the package; see ``suggest``, ``execute`` and ``Model``.

    >>> import placer
    >>> s = placer.suggest("room.json", "nightstand")
    >>> s.mask.shape          # (4, H, W): orientation N, E, S, W; row 0 south
    >>> s.program             # 'and(attach(wall2,up),align(obj1))'
    >>> s.placements[:3]      # [(x, y, heading), ...]
"""

from ._placer import Model, PlacerError, Placements, __version__, execute, suggest

__all__ = ["Model", "PlacerError", "Placements", "execute", "suggest", "__version__"]
