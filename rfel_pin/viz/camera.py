"""Where to put Meshcat's camera: face on to the task's circle, with everything in view."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..exceptions import InvalidInput

#: Vertical field of view of Meshcat's default perspective camera [deg].
CAMERA_FOV = 75.0


def camera_pose(
    points: Any,
    target: Any,
    *,
    normal: Any = None,
    tilt: tuple[float, float] = (0.0, 0.0),
    aspect: float = 16 / 9,
    margin: float = 1.1,
    pad: float = 0.0,
    fov: float = CAMERA_FOV,
) -> FloatArray:
    """Camera position [m] that looks at ``target`` and fits all ``points`` in view.

    The camera sits on the line through ``target`` along ``normal`` (the desired circle's
    plane normal: the circle is seen face on); the sign of ``normal`` puts the camera on the
    side of -y, so that for the paper's arm in the x-z plane x runs to the right and z up.
    Without ``normal``, an oblique view from ``(1, -1, 0.6)``.  ``tilt`` then turns the view
    axis about world z and raises it; a normal close to vertical is tilted to 35 deg from
    the vertical so world z stays the screen's up direction.

    Args:
        points: points to keep in view [m], shape ``(K, 3)``.
        target: point the camera looks at [m], shape ``(3,)``.
        normal: viewing axis (any sign), shape ``(3,)``, or ``None``.
        tilt: azimuth about world z and elevation added to the view axis [deg].
        aspect: width / height of the view.
        margin: extra room around the points (1 = tight).
        pad: room added around each point [m] (points are mesh origins, meshes extend).
        fov: vertical field of view [deg].
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    c = np.asarray(target, dtype=float).reshape(3)
    d = np.array([1.0, -1.0, 0.6]) if normal is None else np.asarray(normal, float).reshape(3)
    if not np.linalg.norm(d) > 0:
        raise InvalidInput(f"normal must be a non-zero vector; got {normal!r}")
    d = d / np.linalg.norm(d)
    if abs(d[1]) > 1e-6:
        d = d if d[1] < 0 else -d  # camera on the -y side
    elif abs(d[0]) > 1e-6:
        d = d if d[0] > 0 else -d
    azimuth, elevation = (math.radians(a) for a in tilt)
    if azimuth or elevation:
        ca, sa = math.cos(azimuth), math.sin(azimuth)
        d = np.array([ca * d[0] - sa * d[1], sa * d[0] + ca * d[1], d[2]])
        horizontal = math.hypot(d[0], d[1])
        lift = math.atan2(d[2], horizontal) + elevation
        if horizontal > 1e-9:
            d = np.array(
                [math.cos(lift) * d[0] / horizontal, math.cos(lift) * d[1] / horizontal, 0.0]
            ) + np.array([0.0, 0.0, math.sin(lift)])
    if abs(d[2]) > math.cos(math.radians(35.0)):
        horizontal_axis = np.array([d[0], d[1], 0.0])
        if np.linalg.norm(horizontal_axis) < 1e-6:
            horizontal_axis = np.array([0.0, -1.0, 0.0])
        horizontal_axis /= np.linalg.norm(horizontal_axis)
        from_vertical = math.radians(35.0)
        d = (
            math.cos(from_vertical) * np.sign(d[2] or 1.0) * np.array([0.0, 0.0, 1.0])
            + math.sin(from_vertical) * horizontal_axis
        )
    d = d / np.linalg.norm(d)
    up = np.array([0.0, 0.0, 1.0])
    right = np.cross(-d, up)
    right /= np.linalg.norm(right)
    up = np.cross(right, -d)
    tan_v = math.tan(math.radians(fov) / 2)
    tan_h = tan_v * aspect
    rel = pts - c
    depth = rel @ d + pad  # towards the camera
    need = np.concatenate(
        [
            (np.abs(rel @ up) + pad) / tan_v * margin + depth,
            (np.abs(rel @ right) + pad) / tan_h * margin + depth,
            [0.3],
        ]
    )
    return np.asarray(c + float(need.max()) * d, dtype=float)


def plane_normal(points: FloatArray) -> FloatArray | None:
    """Normal of the best-fit plane of ``points``, or ``None`` if they are not planar."""
    if points.shape[0] < 3:
        return None
    centred = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    if sv[1] < 1e-9 or sv[2] > 1e-3 * sv[0]:
        return None
    return np.asarray(vt[2], dtype=float)


__all__ = ["CAMERA_FOV", "camera_pose", "plane_normal"]
