"""numpy entry points for the per-step code, without the dispatch it does not need.

``np.concatenate`` checks every argument for ``__array_function__`` overrides (NEP 18)
before doing anything, which costs about a third of a small concatenate.  The per-step code
(the simulation loop, the controllers' input stacking) only ever passes float64 ndarrays that
were checked at the public boundary, so it calls the implementation directly.  numpy keeps it
as ``_implementation``; where a numpy version lacks it, the public function is used.
"""

from __future__ import annotations

import numpy as np

#: ``np.concatenate`` for ndarrays only (same arguments, same results).
concatenate = getattr(np.concatenate, "_implementation", np.concatenate)
