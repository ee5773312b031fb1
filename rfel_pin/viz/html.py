"""One self-contained HTML file that replays a run in Meshcat's viewer, offline.

The page inlines meshcat's own bundled viewer (``meshcat/viewer/dist/main.min.js`` of the
installed package, the file ``meshcat-server`` itself inlines for ``static_html()``) and
the scene as the msgpack commands a meshcat-server would send (gzipped, base64), handed to
the viewer in order when the page loads.  It references no URL: it plays from a
``file://`` path with no network.
"""

from __future__ import annotations

import base64
import gzip
import json
import os
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._atomic import atomic_write
from ..exceptions import InvalidInput
from ._meshcat import meshcat
from .scene import TRAIL_NODE, MeshcatScene, desired_path, frame_indices
from .windows import RecordingWindow

if TYPE_CHECKING:
    from ..robot import Robot
    from ..simulation.result import SimulationResult


def viewer_js() -> str:
    """The viewer bundle shipped in the installed meshcat package (three.js, msgpack, GUI)."""
    path = Path(meshcat.viewer_assets_path()) / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


#: The page; ``@NAME@`` markers are filled in one pass by :func:`scene_html`.
_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>@TITLE@</title>
<style>
body { margin: 0; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; }
#rfel-caption { position: absolute; left: 8px; bottom: 8px; padding: 4px 8px;
  font: 14px/1.3 sans-serif; color: #fff; background: rgba(0, 0, 0, 0.45);
  border-radius: 4px; pointer-events: none; white-space: pre; }
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="rfel-caption"></div>
<script>
@VIEWER_JS@
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
(function () {
  var scene = @PAYLOAD@;
  var caption = document.getElementById("rfel-caption");
  function bytes(text) {
    var raw = atob(text), out = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) out[i] = raw.charCodeAt(i);
    return out;
  }
  function apply(message) {
    viewer.handle_command_bytearray(message);
  }
  // The commands, in order: base64 msgpack each, or one gzip of length-prefixed messages.
  function load() {
    if (!scene.gzip) {
      for (var i = 0; i < scene.commands.length; i++) apply(bytes(scene.commands[i]));
      return Promise.resolve();
    }
    var stream = new Blob([bytes(scene.gzip)]).stream();
    var inflated = stream.pipeThrough(new DecompressionStream("gzip"));
    return new Response(inflated).arrayBuffer().then(function (buffer) {
      var all = new Uint8Array(buffer), view = new DataView(buffer), at = 0;
      while (at < all.length) {
        var n = view.getUint32(at, true);
        apply(all.slice(at + 4, at + 4 + n));
        at += 4 + n;
      }
    });
  }
  var times = scene.trail_times, shown = -1;
  // Frames with time <= t: the trail is one polyline revealed up to the current frame.
  function count(t) {
    var lo = 0, hi = times.length;
    while (lo < hi) {
      var mid = (lo + hi) >> 1;
      if (times[mid] <= t + 1e-9) lo = mid + 1; else hi = mid;
    }
    return lo;
  }
  function tick() {
    var t = viewer.animator.time || 0;
    if (times.length) {
      var node = viewer.scene_tree.find(scene.trail_path);
      var n = count(t);
      if (node.object && node.object.geometry && n !== shown) {
        node.object.geometry.setDrawRange(0, n);
        shown = n;
        viewer.set_dirty();
      }
    }
    caption.textContent = scene.caption + "t = " + (t + scene.t0).toFixed(2) + " s";
    requestAnimationFrame(tick);
  }
  load().then(function () {
    if (scene.controls) {
      // open the panel on its animation controls; the scene tree folds away
      viewer.gui.open();
      if (viewer.gui.__folders.Scene) viewer.gui.__folders.Scene.close();
    }
    tick();
    window.rfelReplay = { duration: scene.duration, frames: times.length };
    document.body.setAttribute("data-rfel-ready", "1");
  }, function (error) {
    caption.textContent = "this browser could not unpack the scene: " + error;
  });
})();
</script>
</body>
</html>
"""


def scene_html(
    window: RecordingWindow,
    *,
    title: str = "rfel_pin",
    caption: str = "",
    trail_times: Any = (),
    t0: float = 0.0,
    controls: bool = True,
    compress: bool = True,
) -> str:
    """The recorded scene of ``window`` as one standalone HTML page.

    Args:
        window: the recording holding the scene and its animation.
        title: page title.
        caption: text shown at the bottom left, before the current time.
        trail_times: time of each trail point from the start [s]; the trail polyline is
            drawn up to the animation's current time.  Empty: the trail is drawn whole.
        t0: time added to the animation's clock in the caption [s].
        controls: open meshcat's control panel (play, pause, reset, time, speed).
        compress: gzip the scene (meshes are text: about 3x smaller); the page unpacks it
            with the browser's ``DecompressionStream`` (Chromium 80+, Firefox 113+,
            Safari 16.4+).  ``False`` embeds plain base64 messages, readable anywhere.
    """
    duration = float(trail_times[-1]) if len(trail_times) else 0.0
    packed = window.packed()
    payload: dict[str, Any] = {"commands": [], "gzip": ""}
    if compress:
        frames = b"".join(len(b).to_bytes(4, "little") + b for b in packed)
        payload["gzip"] = base64.b64encode(gzip.compress(frames, 6, mtime=0)).decode("ascii")
    else:
        payload["commands"] = [base64.b64encode(b).decode("ascii") for b in packed]
    payload.update(
        {
            "trail_path": [p for p in ("meshcat/" + TRAIL_NODE + "/<object>").split("/") if p],
            "trail_times": [round(float(t), 6) for t in trail_times],
            "caption": caption,
            "t0": float(t0),
            "duration": duration,
            "controls": bool(controls),
        }
    )
    fills = {
        "TITLE": _escape(title),
        "VIEWER_JS": viewer_js().replace("</script", "<\\/script"),
        "PAYLOAD": json.dumps(payload, separators=(",", ":")).replace("</", "<\\/"),
    }
    return re.sub(r"@(TITLE|VIEWER_JS|PAYLOAD)@", lambda m: fills[m.group(1)], _TEMPLATE)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _controller_name(meta: dict[str, Any]) -> str:
    ctrl = meta.get("controller")
    if isinstance(ctrl, dict):
        ctrl = ctrl.get("name") or ctrl.get("type")
    return str(ctrl) if ctrl else ""


def export_html(
    result: SimulationResult,
    robot: Robot,
    path: str | os.PathLike[str],
    fps: float = 30.0,
    *,
    title: str | None = None,
    loop: bool = True,
    controls: bool = True,
    collisions: bool = False,
    compress: bool = True,
) -> Path:
    """Write one self-contained HTML file that replays ``result`` in Meshcat's viewer.

    The page plays at once (real time, repeating when ``loop``), with meshcat's controls
    (play, pause, reset, time scrubber, speed).  It shows the arm's URDF meshes, the desired
    path, the actual trail (one polyline revealed as the run goes) and the desired point.
    The file is written to a temporary name and renamed, so it is never seen half written.

    Args:
        result: the run to replay.
        robot: the arm it ran on (for the meshes and kinematics).
        path: the ``.html`` file to write; its folder must exist.
        fps: frames per second of simulated time kept in the file [1/s]; the samples in
            between are dropped to keep the file small.
        title: page title; default robot and controller names.
        loop: repeat the animation forever (else play once).
        controls: open meshcat's control panel.
        collisions: embed the collision geometry too (hidden, larger file).
        compress: gzip the scene inside the file (see :func:`scene_html`).

    Returns:
        The path written.

    Raises:
        InvalidInput: the result has no samples, does not match ``robot``, or the folder of
            ``path`` does not exist.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise InvalidInput(f"folder {str(path.parent)!r} of the HTML path does not exist")
    if result.n_samples == 0:
        raise InvalidInput("result has no samples to replay")
    if result.q.shape[1] != robot.nq:
        raise InvalidInput(
            f"result.q has {result.q.shape[1]} columns but robot {robot.name!r} has nq={robot.nq}"
        )
    idx = frame_indices(result.t, fps)
    times = result.t[idx] - result.t[0]
    scene = MeshcatScene(robot, collisions=collisions)
    points, closed = desired_path(result)
    if points.shape[0] >= 2:
        scene.set_desired_path(points, closed=closed)
    trail = np.asarray(result.x[idx], dtype=float)
    scene.set_trail(trail)
    scene.display(result.q[idx[0]])
    scene.set_marker(result.x_d[idx[0]])
    scene.frame_run(result.q[idx], trail)
    scene.set_animation(
        scene.animation(result.q[idx], result.x_d[idx], times=times, fps=fps), loop=loop
    )
    controller = _controller_name(result.meta)
    name = " - ".join(s for s in (robot.name, controller) if s)
    html = scene_html(
        scene.window,
        title=title if title is not None else f"{name} (rfel_pin replay)",
        caption=f"{name}\n" if name else "",
        trail_times=times,
        t0=float(result.t[0]),
        controls=controls,
        compress=compress,
    )
    return atomic_write(path, html.encode("utf-8"))
