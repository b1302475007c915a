"""Real-time links: how the host reaches the robot's real-time target.

:class:`RealTimeLink` is the abstract interface the hardware plant drives.
Three links ship:

* :class:`NoHardwareLink`, the default: refuses to connect, saying how to
  configure a real one;
* :class:`TcpLink`, the host side of the ``adaptix-rt`` protocol
  (:mod:`adaptix.rt.protocol`) to any target that speaks it, e.g. a
  MicroLabBox program;
* :class:`adaptix.rt.loopback.LoopbackLink`, a :class:`TcpLink` to a
  simulation plant served in another process on 127.0.0.1.
"""

from __future__ import annotations

import itertools
import socket
import time
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any

from .protocol import (
    Ack,
    BlockData,
    Bye,
    Configure,
    Describe,
    ErrorMessage,
    FrameChannel,
    Heartbeat,
    Hello,
    LinkClosedError,
    LinkError,
    LinkTimeoutError,
    MalformedMessageError,
    NoHardwareError,
    PROTOCOL_VERSION,
    Ping,
    Pong,
    Reset,
    RobotError,
    SafeState,
    StartBlock,
)

__all__ = [
    "LinkError",
    "LinkTimeoutError",
    "LinkClosedError",
    "MalformedMessageError",
    "NoHardwareError",
    "NoHardwareLink",
    "RealTimeLink",
    "RobotError",
    "TcpLink",
]


class RealTimeLink(ABC):
    """The host's view of the robot's real-time target.

    Every method raises a :class:`LinkError` subclass when the link fails. The
    hardware plant calls them in this order per block: :meth:`heartbeat`,
    :meth:`send_command`, :meth:`start_block`, :meth:`receive_block`; and
    :meth:`command_safe_state` whenever anything goes wrong.
    """

    @abstractmethod
    def connect(self) -> Describe:
        """Open the link and shake hands; returns the target's description
        (total mass, motor constants, number of motors, accepted parameters)."""

    @abstractmethod
    def close(self) -> None:
        """Say goodbye (the target goes to its safe state) and release the link. Idempotent."""

    @abstractmethod
    def heartbeat(self, timeout_s: float) -> None:
        """Round trip outside blocks; ``LinkTimeoutError`` if no answer within ``timeout_s`` (s)."""

    @abstractmethod
    def send_command(self, gait: str, gait_settings: Mapping[str, Any], values_si: Mapping[str, float]) -> None:
        """Configure the next block: gait name, gait settings, every parameter by name (SI)."""

    @abstractmethod
    def start_block(self, block_id: int, n_strides: int) -> None:
        """Start walking a block of ``n_strides`` strides with the configured values."""

    @abstractmethod
    def receive_block(self, block_id: int, heartbeat_timeout_s: float, block_timeout_s: float) -> BlockData:
        """Wait for the block's sampled signals.

        Raises ``LinkTimeoutError`` when the target is silent for longer than
        ``heartbeat_timeout_s`` (s) or the block takes longer than
        ``block_timeout_s`` (s); ``MalformedMessageError`` on bad data.
        """

    @abstractmethod
    def command_safe_state(self, reason: str, timeout_s: float) -> bool:
        """Command motors to zero current and valves vented; True exactly when
        the target's acknowledgement arrived within ``timeout_s`` (s), also
        through a stream damaged by the fault that called for it. Raises
        ``LinkError`` when the command could not even be sent."""

    @abstractmethod
    def reset(self, seed: int) -> None:
        """Ask the target to return to its initial state (and leave its safe state)."""


class NoHardwareLink(RealTimeLink):
    """The link used when none is configured: every operation fails, saying how to configure one."""

    MESSAGE = (
        "no hardware connected: the hardware plant has link = 'none'. Set link = 'tcp' with "
        "host and port of a real-time target speaking the adaptix-rt protocol (e.g. the MicroLabBox "
        "program of docs/hardware.md), or link = 'loopback' to serve a simulation plant in another "
        "process; or pass your own RealTimeLink to HardwarePlant(link=...)."
    )

    def connect(self) -> Describe:
        raise NoHardwareError(self.MESSAGE)

    def close(self) -> None:
        pass

    def heartbeat(self, timeout_s: float) -> None:
        raise NoHardwareError(self.MESSAGE)

    def send_command(self, gait, gait_settings, values_si) -> None:
        raise NoHardwareError(self.MESSAGE)

    def start_block(self, block_id: int, n_strides: int) -> None:
        raise NoHardwareError(self.MESSAGE)

    def receive_block(self, block_id, heartbeat_timeout_s, block_timeout_s) -> BlockData:
        raise NoHardwareError(self.MESSAGE)

    def command_safe_state(self, reason: str, timeout_s: float) -> bool:
        raise NoHardwareError(self.MESSAGE)

    def reset(self, seed: int) -> None:
        raise NoHardwareError(self.MESSAGE)


class TcpLink(RealTimeLink):
    """Host side of the ``adaptix-rt`` protocol over TCP.

    Args:
        host, port: the target's address.
        connect_timeout_s: for the TCP connection and the hello/describe handshake (s).
        command_timeout_s: for the acknowledgement of each command (s).
        heartbeat_period_s: how often the target must send heartbeats during a
            block, and how often the host sends its own (s).
        host_watchdog_s: silence from the host after which the target must go
            to its safe state on its own (s).
    """

    def __init__(
        self,
        host: str,
        port: int,
        *,
        connect_timeout_s: float = 10.0,
        command_timeout_s: float = 2.0,
        heartbeat_period_s: float = 0.1,
        host_watchdog_s: float = 1.0,
    ):
        self.host, self.port = host, port
        self.connect_timeout_s = connect_timeout_s
        self.command_timeout_s = command_timeout_s
        self.heartbeat_period_s = heartbeat_period_s
        self.host_watchdog_s = host_watchdog_s
        self.description: Describe | None = None
        self._channel: FrameChannel | None = None
        self._seq = itertools.count(1)

    # -- connection ---------------------------------------------------------------

    def connect(self) -> Describe:
        if self._channel is not None:
            return self.description
        try:
            sock = socket.create_connection((self.host, self.port), timeout=self.connect_timeout_s)
        except OSError as exc:
            raise LinkError(f"cannot connect to the real-time target at {self.host}:{self.port}: {exc}") from None
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # small frames must not wait for Nagle
        self._channel = FrameChannel(sock, peer_is_target=True)
        try:
            self._channel.send(Hello(heartbeat_period_s=self.heartbeat_period_s, host_watchdog_s=self.host_watchdog_s))
            reply = self._await(lambda m: isinstance(m, Describe), self.connect_timeout_s, "describe")
        except LinkTimeoutError:
            self.close()
            raise LinkTimeoutError(
                f"the real-time target at {self.host}:{self.port} accepted the connection but sent no describe "
                f"within connect_timeout_s = {self.connect_timeout_s} s (is it an adaptix-rt target, protocol "
                f"version {PROTOCOL_VERSION}?)"
            ) from None
        except LinkError as exc:
            self.close()
            raise type(exc)(f"handshake with the real-time target at {self.host}:{self.port} failed: {exc}") from None
        self.description = reply
        return reply

    def close(self) -> None:
        channel, self._channel = self._channel, None
        if channel is None:
            return
        try:
            channel.send(Bye())
        except LinkError:
            pass  # the target is gone; its own watchdog puts it in the safe state
        channel.close()

    @property
    def connected(self) -> bool:
        return self._channel is not None

    def _require(self) -> FrameChannel:
        if self._channel is None:
            raise LinkClosedError("the link is not connected")
        return self._channel

    # -- commands -----------------------------------------------------------------

    def heartbeat(self, timeout_s: float) -> None:
        seq = next(self._seq)
        self._require().send(Ping(seq=seq))
        self._await(lambda m: isinstance(m, Pong) and m.seq == seq, timeout_s, "pong (heartbeat)", seq=seq)

    def send_command(self, gait: str, gait_settings: Mapping[str, Any], values_si: Mapping[str, float]) -> None:
        seq = next(self._seq)
        message = Configure(seq=seq, gait=gait, gait_settings=dict(gait_settings), values_si=dict(values_si))
        self._require().send(message)
        self._await_ack(seq, "configure")

    def start_block(self, block_id: int, n_strides: int) -> None:
        seq = next(self._seq)
        self._require().send(StartBlock(seq=seq, block_id=block_id, n_strides=n_strides))
        self._await_ack(seq, "start_block")

    def reset(self, seed: int) -> None:
        seq = next(self._seq)
        self._require().send(Reset(seq=seq, seed=seed))
        self._await_ack(seq, "reset")

    def command_safe_state(self, reason: str, timeout_s: float) -> bool:
        """The safe-state exchange: it tolerates the fault that called for it.

        The command is sent, and sent again every ``heartbeat_period_s`` with
        the same ``seq`` (the target acknowledges each; a lost command or a
        lost acknowledgement costs one period), while the host reads on
        through the stream resynchronising (:meth:`FrameChannel.recv`):
        frames lost, repeated, reordered or corrupted before the
        acknowledgement, and the late frames of the abandoned block, are
        skipped. True when an ``ack`` of this ``seq`` arrives within
        ``timeout_s`` (s); False at the timeout, when the connection closes
        or when the target refuses the command.
        """
        channel = self._require()
        seq = next(self._seq)
        command = SafeState(seq=seq, reason=reason)
        channel.send(command)  # a LinkError here: the command could not even be sent
        start = last_sent = time.monotonic()
        sending = True
        while (now := time.monotonic()) - start < timeout_s:
            if sending and now - last_sent >= self.heartbeat_period_s:
                try:
                    channel.send(command)
                except LinkError:
                    sending = False  # the connection is gone; what it delivered may still be read
                last_sent = now
            wait = min(self.heartbeat_period_s - (now - last_sent), timeout_s - (now - start))
            try:
                message = channel.recv(max(wait, 0.0), resynchronise=True)
            except LinkError:  # closed: no acknowledgement can come any more
                return False
            if isinstance(message, Ack) and message.seq == seq:
                return True
            if isinstance(message, ErrorMessage) and message.seq == seq:
                return False  # the target refused the safe state itself
        return False

    def receive_block(self, block_id: int, heartbeat_timeout_s: float, block_timeout_s: float) -> BlockData:
        channel = self._require()
        start = time.monotonic()
        last_heard = last_sent = start
        while True:
            now = time.monotonic()
            if now - start > block_timeout_s:
                raise LinkTimeoutError(f"block {block_id} did not finish within block_timeout_s = {block_timeout_s} s")
            if now - last_sent >= self.heartbeat_period_s:
                channel.send(Heartbeat(block_id=block_id, elapsed_s=now - start))
                last_sent = now
            wait = min(self.heartbeat_period_s, heartbeat_timeout_s - (now - last_heard), block_timeout_s - (now - start))
            try:
                message = channel.recv(max(wait, 0.0))
            except LinkClosedError as exc:
                raise LinkClosedError(
                    f"lost the robot's heartbeat in block {block_id}: {exc} after {time.monotonic() - start:.3f} s"
                ) from None
            now = time.monotonic()
            if message is None:
                if now - last_heard > heartbeat_timeout_s:
                    raise LinkTimeoutError(
                        f"no heartbeat from the robot within heartbeat_timeout_s = {heartbeat_timeout_s} s "
                        f"in block {block_id} (silent for {now - last_heard:.3f} s)"
                    )
                continue
            last_heard = now
            if isinstance(message, Heartbeat):
                if message.block_id != block_id:
                    raise MalformedMessageError(f"heartbeat for block {message.block_id} while block {block_id} runs")
                continue
            if isinstance(message, ErrorMessage):
                raise RobotError(f"robot reported an error in block {block_id}: {message.message}")
            if isinstance(message, BlockData):
                self._check_block(message, block_id)
                return message
            raise MalformedMessageError(f"unexpected {message.type} frame while block {block_id} runs")

    # -- helpers ------------------------------------------------------------------

    def _check_block(self, data: BlockData, block_id: int) -> None:
        if data.block_id != block_id:
            raise MalformedMessageError(f"block_data for block {data.block_id} while waiting for block {block_id}")
        expected = self.description.n_motors if self.description else None
        if expected is not None and data.time_s and data.n_motors != expected:
            raise MalformedMessageError(
                f"block_data has {data.n_motors} motors per sample but the robot described {expected}"
            )

    def _await_ack(self, seq: int, what: str) -> None:
        self._await(lambda m: isinstance(m, Ack) and m.seq == seq, self.command_timeout_s, f"{what} acknowledgement", seq=seq)

    def _await(self, wanted, timeout_s: float, what: str, *, seq: int | None = None):
        """The first message satisfying ``wanted`` within ``timeout_s``; errors for anything else."""
        channel = self._require()
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            message = channel.recv(remaining) if remaining > 0 else None
            if message is None:
                raise LinkTimeoutError(f"no {what} from the robot within {timeout_s} s")
            if wanted(message):
                return message
            if isinstance(message, ErrorMessage) and (message.seq is None or message.seq == seq):
                raise RobotError(f"robot refused {what.split()[0]}: {message.message}")
            raise MalformedMessageError(f"unexpected {message.type} frame while waiting for {what}")
