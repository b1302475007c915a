"""A frame-level fault-injection proxy for the ``adaptix-rt`` link.

:class:`FaultProxy` listens on 127.0.0.1, forwards one host connection to a
real-time target frame by frame, and does to chosen frames what a broken
network, switch or target program would: drop, delay, duplicate, reorder,
corrupt or rewrite them, cut the connection, or freeze (stop forwarding while
keeping the connection open). Point a hardware plant with ``link = "tcp"``
at :attr:`FaultProxy.port` to check that every such fault ends the block
invalid, with the safe state commanded and the reason recorded: the tests of
``tests/rt/test_faults.py`` do so against the loopback target, and a
MicroLabBox program can be checked the same way.

Written by hand because the faults act on this protocol's frames (their
numbers, CRCs and JSON payloads), which no generic proxy knows. It lives at
most ``lifetime_s`` seconds, so a test using it is bounded in time.
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from .protocol import RawFrame, frame_crc, pop_raw_frame

Action = Literal["drop", "delay", "duplicate", "reorder", "corrupt", "corrupt_length", "rewrite", "cut", "freeze"]
Direction = Literal["to_target", "to_host"]


@dataclass(frozen=True)
class FrameFault:
    """One fault, done once, to the ``occurrence``-th frame of type ``message_type``
    travelling in ``direction``.

    Attributes:
        action: ``drop`` (never forwarded), ``delay`` (held ``delay_s`` s, and
            everything behind it with it), ``duplicate`` (forwarded twice),
            ``reorder`` (forwarded after the next frame), ``corrupt`` (one
            payload byte flipped, CRC left as sent), ``corrupt_length``
            (the header's length halved, CRC left as sent: the receiver
            takes a short payload that fails the CRC, and finds the rest of
            it where the next header should be), ``rewrite`` (payload
            replaced by ``rewrite(payload_dict)`` with a correct CRC: a
            change the integrity check cannot see), ``cut`` (both connections
            closed instead of forwarding), ``freeze`` (nothing forwarded any
            more either way; connections left open).
    """

    action: Action
    direction: Direction
    message_type: str
    occurrence: int = 1
    delay_s: float = 0.0
    rewrite: Callable[[dict[str, Any]], dict[str, Any]] | None = None


class FaultProxy:
    """Forward one connection from the host to ``target`` (host, port), injecting ``faults``.

    Use as a context manager; :attr:`port` is where the host connects.
    :attr:`injected` lists the faults done, in order.
    """

    def __init__(self, target: tuple[str, int], faults: list[FrameFault] | tuple = (), *, lifetime_s: float = 30.0):
        self.target = target
        self.faults = list(faults)
        self.lifetime_s = lifetime_s
        self.injected: list[FrameFault] = []
        self._seen: dict[tuple[str, str], int] = {}
        self._lock = threading.Lock()
        self._frozen = threading.Event()
        self._closed = threading.Event()
        self._sockets: list[socket.socket] = []
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self._threads = [threading.Thread(target=self._accept, daemon=True, name="fault-proxy-accept")]
        self._threads[0].start()
        self._deadline = threading.Timer(lifetime_s, self.close)
        self._deadline.daemon = True
        self._deadline.start()

    def __enter__(self) -> FaultProxy:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close every connection and stop forwarding (idempotent)."""
        self._closed.set()
        self._deadline.cancel()
        for sock in [self.listener, *self._sockets]:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            sock.close()
        for thread in self._threads:
            if thread is not threading.current_thread():
                thread.join(5.0)

    # -- forwarding ---------------------------------------------------------------

    def _accept(self) -> None:
        self.listener.settimeout(self.lifetime_s)
        try:
            host, _ = self.listener.accept()
            target = socket.create_connection(self.target, timeout=5.0)
        except OSError:
            return
        if self._closed.is_set():
            host.close()
            target.close()
            return
        for sock in (host, target):
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            sock.settimeout(None)
        self._sockets += [host, target]
        for source, sink, direction in ((host, target, "to_target"), (target, host, "to_host")):
            thread = threading.Thread(
                target=self._pump, args=(source, sink, direction), daemon=True, name=f"fault-proxy-{direction}"
            )
            self._threads.append(thread)
            thread.start()

    def _pump(self, source: socket.socket, sink: socket.socket, direction: Direction) -> None:
        buffer = bytearray()
        held: RawFrame | None = None  # a frame being reordered
        try:
            while not self._closed.is_set():
                chunk = source.recv(1 << 16)
                if not chunk:
                    break
                if self._frozen.is_set():
                    continue  # swallow everything, answer nothing
                buffer.extend(chunk)
                while (frame := pop_raw_frame(buffer)) is not None:
                    out, held = self._apply(frame, direction, held)
                    if out is None:  # cut or freeze
                        return
                    for item in out:
                        sink.sendall(item)
        except (OSError, ValueError):  # a closed socket, or a frame the proxy cannot parse
            pass
        finally:
            if not self._frozen.is_set():
                try:
                    sink.shutdown(socket.SHUT_WR)  # pass the end of the stream on
                except OSError:
                    pass

    def _apply(self, frame: RawFrame, direction: Direction, held: RawFrame | None):
        """What to send for ``frame``: a list of byte strings (None: stop
        forwarding), and the frame now held back for reordering."""
        fault = self._match(frame, direction)
        out: list[bytes] = []
        if fault is None:
            out.append(frame.to_bytes())
        elif fault.action == "drop":
            pass
        elif fault.action == "delay":
            time.sleep(fault.delay_s)
            out.append(frame.to_bytes())
        elif fault.action == "duplicate":
            out += [frame.to_bytes(), frame.to_bytes()]
        elif fault.action == "reorder":
            return out, frame
        elif fault.action == "corrupt":
            body = bytearray(frame.body)
            body[len(body) // 2] ^= 0x20
            out.append(RawFrame(frame.version, frame.number, frame.crc, bytes(body)).to_bytes())
        elif fault.action == "corrupt_length":
            out.append(frame.to_bytes(length=len(frame.body) // 2))
        elif fault.action == "rewrite":
            body = json.dumps(fault.rewrite(json.loads(frame.body)), separators=(",", ":")).encode()
            out.append(RawFrame(frame.version, frame.number, frame_crc(frame.number, body), body).to_bytes())
        elif fault.action == "cut":
            for sock in self._sockets:
                try:
                    sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
            return None, None
        elif fault.action == "freeze":
            self._frozen.set()
            return None, None
        if held is not None:  # the held frame goes after the one that overtook it
            out.append(held.to_bytes())
        return out, None

    def _match(self, frame: RawFrame, direction: Direction) -> FrameFault | None:
        try:
            kind = json.loads(frame.body).get("type", "")
        except ValueError:
            kind = ""
        with self._lock:
            key = (direction, kind)
            self._seen[key] = count = self._seen.get(key, 0) + 1
            for fault in self.faults:
                if (fault.direction, fault.message_type, fault.occurrence) == (direction, kind, count):
                    if fault not in self.injected:
                        self.injected.append(fault)
                        return fault
        return None
