"""Fakes for the hardware-path tests (tests/rt): a plant and gait with known
signals, served over the loopback link by their import paths
(``rt_fakes:FakePlant``), and a scripted target."""

from __future__ import annotations

import math
import os
import signal
import socket
import threading
import time
from collections.abc import Callable

import numpy as np
from pydantic import Field

from adaptix.parameters import ParameterSpace, ParameterSpec
from adaptix.plant import Gait, Plant, Settings
from adaptix.records import BlockRecord, RobotFigures
from adaptix.rt.protocol import (
    Ack,
    Bye,
    Configure,
    Describe,
    FrameChannel,
    Hello,
    MotorConstantsMessage,
    Ping,
    Pong,
    SafeState,
    StartBlock,
)
from adaptix_uped.hardware import robot_parameters, uped_motor_constants

MOTOR = uped_motor_constants()
MASS_KG = 8.2
N_MOTORS = 4


# ----------------------------------------------------------------- fake plant and gait


class FakeGaitSettings(Settings):
    hip_velocity_deg_s: float = 105.0


class FakeGait(Gait):
    """Stride angle r only; stride period 4 r / omega as for a trot."""

    Settings = FakeGaitSettings

    def parameters(self) -> list[ParameterSpec]:
        return [
            ParameterSpec(
                name="stride_angle", initial=12, lower=10, upper=25, unit="deg", si_per_unit=math.pi / 180, step=0.3
            )
        ]

    def stride_period_s(self, values_si) -> float:
        return 4 * values_si["stride_angle"] / math.radians(self.settings.hip_velocity_deg_s)

    def targets(self, t_s, values_si) -> np.ndarray:
        return np.zeros(N_MOTORS)


class FakePlantSettings(Settings):
    sample_period_s: float = 2e-3
    misbehave: str = Field(default="no", pattern="^(no|freeze|crash|sleep|three_motors|nan)$")
    sleep_s: float = 0.0


class FakePlant(Plant):
    """Known currents and hip velocities: amplitudes follow P_td and r, plus seeded noise."""

    Settings = FakePlantSettings

    def __init__(self, settings=None):
        super().__init__(settings)
        self.reset(0)

    def robot_figures(self) -> RobotFigures:  # noqa: D102
        return RobotFigures(MASS_KG, MOTOR, N_MOTORS, self.settings.sample_period_s)

    def parameters(self):
        return robot_parameters()

    def reset(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def run_block(self, gait, values_si, n_strides=5) -> BlockRecord:
        how = self.settings.misbehave
        if how == "freeze":  # mid-block the whole target stops: no heartbeat, socket stays open
            time.sleep(0.2)
            os.kill(os.getpid(), signal.SIGSTOP)
        if how == "crash":
            os._exit(3)
        if how == "sleep":
            time.sleep(self.settings.sleep_s)
        period = gait.stride_period_s(values_si)
        dt = self.settings.sample_period_s
        n = int(round(n_strides * period / dt))
        t = np.arange(n) * dt
        phase = np.array([0.0, math.pi, math.pi, 0.0])  # diagonal pairs in antiphase
        wave = np.sin(2 * math.pi * t[:, None] / period + phase)
        current = values_si["touchdown_pressure"] / 1e5 * 0.3 * (1 + wave) + self.rng.normal(0, 0.01, (n, 4))
        omega = 4 * values_si["stride_angle"] / period * np.sign(wave)  # the hip speed of any two-beat gait
        if how == "three_motors":
            current = current[:, :3]
        if how == "nan":
            current[5, 1] = float("nan")
        distance = 0.04 * math.degrees(values_si["stride_angle"]) / 12 * n_strides
        return BlockRecord(
            time_s=t,
            sample_period_s=np.full(n, dt),
            motor_current_a=current,
            joint_velocity_rad_s=omega,
            forward_distance_m=distance,
            mean_forward_velocity_m_s=distance / (n * dt),
            stride_start_s=np.arange(n_strides) * period,
            total_mass_kg=MASS_KG,
            motor=MOTOR,
            extras={"pitch_range_rad": 0.05, "not_measured": float("nan")},
        )


ROBOT_NAMES = [s.name for s in robot_parameters()]
_ROBOT_SPACE = ParameterSpace(robot_parameters())
KNEE_SI = {k: v for k, v in _ROBOT_SPACE.to_si(_ROBOT_SPACE.initial()).items() if k != "touchdown_pressure"}
VALUES_SI = {"touchdown_pressure": 4.5e5, "stride_angle": math.radians(14.0), **KNEE_SI}


def values(**changes) -> dict:
    """VALUES_SI with some values changed; None removes one."""
    out = {**VALUES_SI, **changes}
    return {k: v for k, v in out.items() if v is not None}


def loopback_settings(**plant_settings) -> dict:
    return {
        "link": "loopback",
        "heartbeat_timeout_s": 0.3,
        "block_timeout_s": 10.0,
        "command_timeout_s": 1.0,
        "safe_state_timeout_s": 1.0,  # a target that cannot answer costs the whole wait
        "loopback": {"plant": "rt_fakes:FakePlant", "plant_settings": plant_settings},
    }


def motor_message(motor=None) -> MotorConstantsMessage:
    m = motor or MOTOR
    return MotorConstantsMessage(
        resistance_ohm=m.resistance_ohm, torque_constant_nm_per_a=m.torque_constant_nm_per_a, gear_ratio=m.gear_ratio
    )


def describe_message(**changes) -> Describe:
    """The Describe a healthy FakePlant target sends."""
    fields = dict(total_mass_kg=MASS_KG, motor=motor_message(), n_motors=N_MOTORS, sample_period_s=0.002,
                  parameters=ROBOT_NAMES)
    return Describe(**{**fields, **changes})


class RogueTarget:
    """A thread speaking the target side correctly until start_block, then sending
    the bytes ``bad_frame(number)`` gives for the frame number that is due."""

    def __init__(self, bad_frame: Callable[[int], bytes]):
        self.bad_frame = bad_frame
        self.received: list = []
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        sock, _ = self.listener.accept()
        channel = FrameChannel(sock, peer_is_target=False)
        try:
            while True:
                message = channel.recv(5.0)
                if message is None or isinstance(message, Bye):
                    return
                self.received.append(message)
                if isinstance(message, Hello):
                    channel.send(describe_message())
                elif isinstance(message, Ping):
                    channel.send(Pong(seq=message.seq))
                elif isinstance(message, (Configure, SafeState)):
                    channel.send(Ack(seq=message.seq))
                elif isinstance(message, StartBlock):
                    channel.send(Ack(seq=message.seq))
                    channel._sent += 1  # the bad frame takes the next number
                    sock.sendall(self.bad_frame(channel._sent))
        except Exception:
            return
        finally:
            channel.close()
            self.listener.close()


def assert_short_message(err: str, text: str) -> None:
    """``err`` (a command's stderr) says ``text`` in a message of a line or two
    (the terminal may wrap it), with no traceback."""
    assert "Traceback" not in err, err
    assert text in " ".join(err.split()), err
    assert len(err.strip().splitlines()) <= 4, err
