"""A meshcat scene composed in memory and written as one self-contained HTML page, no server.

:func:`recording_visualizer` gives a ``meshcat.Visualizer`` whose window keeps every command it is
sent (msgpack-encoded, as meshcat's browser client reads them) instead of sending them to a server.
:func:`static_html` writes a page that embeds meshcat's browser client (``main.min.js`` from the
meshcat package) and replays those commands in order when it opens; the scene, its animation and
the camera are then what a live viewer would show. Nothing listens on any port.
"""

from __future__ import annotations

import base64
from pathlib import Path

import meshcat
import msgpack
import numpy as np
import umsgpack


def _extension(obj):
    """What msgpack's C packer does not know: meshcat's typed arrays (umsgpack extensions) and
    numpy scalars."""
    if isinstance(obj, umsgpack.Ext):
        return msgpack.ExtType(obj.type, obj.data)
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot encode {type(obj).__name__} for meshcat")


def pack(lowered) -> bytes:
    """A lowered meshcat command as msgpack bytes: the bytes meshcat's own (pure-Python) umsgpack
    writes, by msgpack's C packer, ~20x faster on an animation's thousands of keyframes."""
    return msgpack.packb(lowered, default=_extension, use_bin_type=True)


class RecordingWindow:
    """Stands in for meshcat's ``ViewerWindow``: commands are kept, not sent."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []
        self.zmq_url = None
        self.web_url = None
        self.server_proc = None

    def send(self, command) -> None:
        self.commands.append(pack(command.lower()))

    def connect_zmq(self) -> None:  # nothing to connect to
        pass

    def close(self) -> None:
        pass


def recording_visualizer() -> meshcat.Visualizer:
    """A Visualizer that records its scene (see :class:`RecordingWindow`)."""
    return meshcat.Visualizer(window=RecordingWindow())


def _client_script() -> str:
    path = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


def static_html(vis: meshcat.Visualizer) -> str:
    """The page for the commands recorded by ``vis`` (made by :func:`recording_visualizer`)."""
    window = vis.window
    if not isinstance(window, RecordingWindow):
        return vis.static_html()  # a live server's scene
    blobs = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in window.commands)
    script = _client_script().replace("</script", "<\\/script")
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>pathctl scene</title>
<style>html, body {{ margin: 0; height: 100%; overflow: hidden; }}
#scene {{ width: 100%; height: 100%; }}</style></head>
<body>
<div id="scene"></div>
<script>{script}</script>
<script>
const viewer = new MeshCat.Viewer(document.getElementById("scene"));
const commands = [
{blobs}
];
for (const text of commands) {{
  const raw = atob(text);
  const bytes = new Uint8Array(raw.length);
  for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
window.pathctlCommands = commands.length;
</script>
</body>
</html>
"""
