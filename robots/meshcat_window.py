"""An in-process meshcat window: records a scene and exports meshcat's standalone HTML, no server.

``meshcat.Visualizer(window=StaticSceneWindow())`` accepts every drawing command a live viewer does.
The commands are applied to a scene tree by meshcat's own server handler
(``ZMQWebSocketBridge.handle_zmq``, called on a small state object instead of a socket-bound
bridge), and :meth:`StaticSceneWindow.get_scene` runs that same handler's ``get_scene`` branch, so
with the default ``float_precision="double"`` the HTML is byte-for-byte what
``vis.static_html()`` returns from a live server for the same commands (a test checks this). The HTML
inlines ``main.min.js`` and every mesh, so it opens offline.
"""

from __future__ import annotations

from typing import Any, Literal

import msgpack
import umsgpack
from meshcat.servers.tree import SceneTree, find_node
from meshcat.servers.zmqserver import ZMQWebSocketBridge

from reference.errors import InvalidParameterError, SaddlewalkError

__all__ = ["StaticSceneWindow"]

FloatPrecision = Literal["double", "single"]


def _ext_type(obj: Any) -> msgpack.ExtType:
    """msgpack's form of the extension values meshcat's ``lower()`` gives (its typed arrays are
    ``umsgpack.Ext``): the C packer then writes the bytes meshcat's ``umsgpack.packb`` writes."""
    if isinstance(obj, umsgpack.Ext):
        return msgpack.ExtType(obj.type, obj.data)
    raise TypeError(f"meshcat command holds a {type(obj).__name__}, which msgpack cannot pack")


class _ReplyCapture:
    """Stands in for the bridge's REP socket: keeps the last reply."""

    def __init__(self) -> None:
        self.reply: bytes | None = None

    def send(self, data: bytes) -> None:
        self.reply = data


class _BridgeState:
    """The attributes ``ZMQWebSocketBridge.handle_zmq`` reads for drawing and ``get_scene`` commands."""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.zmq_socket = _ReplyCapture()

    def forward_to_websockets(self, frames: list[bytes]) -> None:
        """No browser is connected: nothing to forward."""


class StaticSceneWindow:
    """A meshcat ``ViewerWindow`` replacement that keeps the scene in this process.

    Args:
        float_precision: ``"double"`` packs floats as meshcat does (8 bytes); ``"single"`` packs
            them as float32 (4 bytes), which halves animation tracks in the HTML and is exact to
            ~1e-7 relative (1 µm at 10 m).
    """

    web_url: str | None = None

    def __init__(self, *, float_precision: FloatPrecision = "double") -> None:
        if float_precision not in ("double", "single"):
            raise InvalidParameterError("float_precision", float_precision, "'double' or 'single'")
        self._float_precision = float_precision
        self._state = _BridgeState()
        self.n_commands = 0

    def _handle(self, frames: list[bytes]) -> bytes:
        self._state.zmq_socket.reply = None
        ZMQWebSocketBridge.handle_zmq(self._state, frames)
        reply = self._state.zmq_socket.reply
        if reply is None:
            raise SaddlewalkError(f"meshcat's handler gave no reply to {frames[0]!r}")
        return reply

    def send(self, command: Any) -> None:
        """Apply one meshcat command (``SetObject``, ``SetTransform``, ``SetAnimation``, ...)."""
        data = command.lower()
        packed = msgpack.packb(data, use_single_float=self._float_precision == "single",
                               default=_ext_type)
        reply = self._handle([data["type"].encode("utf-8"), data["path"].encode("utf-8"), packed])
        if reply != b"ok":
            raise SaddlewalkError(f"meshcat rejected {data['type']} at {data['path']!r}: {reply!r}")
        self.n_commands += 1

    def get_scene(self) -> str:
        """meshcat's standalone HTML of the scene (what ``Visualizer.static_html()`` returns)."""
        return self._handle([b"get_scene"]).decode("utf-8")

    def recorded(self, path: str) -> dict[str, Any]:
        """The decoded commands stored at scene node ``path`` (e.g. ``"/meshcat/scene/walk/com"``).

        Returns:
            ``{"object": dict | None, "transform": dict | None, "properties": [dict], "animation":
            dict | None}``, each a lowered meshcat command (``set_animation`` lives at ``"/"``).
        """
        node = find_node(self._state.tree, [p for p in path.split("/") if p])
        unpack = umsgpack.unpackb
        return {
            "object": None if node.object is None else unpack(node.object),
            "transform": None if node.transform is None else unpack(node.transform),
            "properties": [unpack(p) for p in node.properties],
            "animation": None if node.animation is None else unpack(node.animation),
        }

    def get_image(self) -> None:
        """Images need a browser; the offline window has none."""
        raise SaddlewalkError("StaticSceneWindow cannot capture images: open the HTML in a browser")
