"""meshcat (and Pinocchio's Meshcat visualizer), imported once and quietly, or a clear error.

Every viz module takes meshcat from here, so that a missing package raises
:class:`~rfel_pin.exceptions.MissingDependency` on first use, and meshcat's import of a
deprecated zmq event loop does not print a warning into the user's session.
"""

from __future__ import annotations

import warnings

from ..exceptions import MissingDependency

try:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.animation
        import meshcat.geometry as mg
        import meshcat.transformations as mtf
        import meshcat.visualizer
        import umsgpack
        import zmq
        from meshcat.servers.tree import SceneTree, find_node, walk
        from pinocchio.visualize import MeshcatVisualizer
except ImportError as _exc:  # pragma: no cover - exercised by a test that hides meshcat
    raise MissingDependency("meshcat", "The Meshcat viewer (rfel_pin.viz)", "viz") from _exc

__all__ = [
    "MeshcatVisualizer",
    "SceneTree",
    "find_node",
    "meshcat",
    "mg",
    "mtf",
    "umsgpack",
    "walk",
    "zmq",
]
