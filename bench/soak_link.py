"""Soak of the hardware path (issue 22): many UPed blocks on the loopback link, a link
fault every ~``--fault-every`` blocks, a resume after each latched fault.

Run: python bench/soak_link.py [--blocks 20000] [--fault-every 500] [--strides 1] [--heartbeat-timeout 0.5]

The host walks the simulated UPed (``uped-hardware`` with its loopback simulation in
another process) through a :class:`~adaptix.rt.faults.FaultProxy`; each connection's
proxy breaks one frame of the ``--fault-every``-th block, cycling through the proxy's
fault kinds. Faults latch, as on a real robot: after each, the operator's steps
(``clear_fault()``, ``reset(seed)``) resume on a fresh connection. Measured: the host's
resident memory (VmRSS) and open file descriptors when the first faulted session has
closed and after the last, the record (every block once, every fault injected recorded
as an invalid block that names it, whether its safe state was acknowledged), and the
time per block.

Checks (exit code 1 when one fails): resident memory grows by less than 10 %, no file
descriptor is left open, every block and every fault is in the record. A script, not a
test: a 20,000-block soak takes hours on the simulation.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
import time
from collections import Counter

from adaptix.registry import default_registry
from adaptix.rt.faults import FaultProxy, FrameFault
from adaptix.rt.hardware import LinkFault
from adaptix.rt.link import TcpLink
from adaptix.rt.loopback import LoopbackLink, start_loopback_server
from adaptix_uped.hardware import UPED_LOOPBACK, UPedHardwarePlant


def _other_pressure(message: dict) -> dict:
    """A configure whose touchdown pressure is changed in flight (the CRC recomputed)."""
    values_si = dict(message["values_si"])
    values_si["touchdown_pressure"] += 0.5e5
    return {**message, "values_si": values_si}


def fault_kinds(nth_block: int, heartbeat_timeout_s: float) -> list[FrameFault]:
    """One fault of each kind, each hitting the ``nth_block``-th block of a connection."""
    block_data = dict(direction="to_host", message_type="block_data", occurrence=nth_block)
    return [
        FrameFault("corrupt", **block_data),
        FrameFault("corrupt_length", **block_data),
        FrameFault("drop", **block_data),
        FrameFault("duplicate", **block_data),  # seen at the next block's first frame
        FrameFault("reorder", **block_data),
        FrameFault("delay", delay_s=3 * heartbeat_timeout_s, **block_data),
        FrameFault("rewrite", "to_target", "configure", occurrence=nth_block, rewrite=_other_pressure),
        FrameFault("cut", **block_data),
    ]


class FaultedLoopbackLink(LoopbackLink):
    """A loopback link whose every connection runs through a new :class:`FaultProxy`
    doing the next fault of ``faults`` (cycled)."""

    def __init__(self, spec, faults: list[FrameFault], **options):
        super().__init__(spec, **options)
        self._faults = itertools.cycle(faults)
        self.proxy: FaultProxy | None = None
        self.injected: list[FrameFault] = []

    def connect(self):
        if self.connected:
            return self.description
        self.process, target_port = start_loopback_server(self.spec, stop_grace_s=self.stop_grace_s)
        self.proxy = FaultProxy(("127.0.0.1", target_port), [next(self._faults)], lifetime_s=24 * 3600.0)
        self.port = self.proxy.port
        try:
            return TcpLink.connect(self)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        super().close()
        proxy, self.proxy = self.proxy, None
        if proxy is not None:
            proxy.close()
            self.injected += proxy.injected


def resident_kib() -> int:
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:"))


def open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def soak(blocks: int, fault_every: int, strides: int, seed: int, heartbeat_timeout_s: float) -> bool:
    settings = {"link": "loopback", "latch_faults": True, "heartbeat_timeout_s": heartbeat_timeout_s,
                "command_timeout_s": 2.0, "safe_state_timeout_s": 3.0}
    link = FaultedLoopbackLink(UPED_LOOPBACK, fault_kinds(fault_every, heartbeat_timeout_s),
                               lookup=default_registry().factory, heartbeat_period_s=heartbeat_timeout_s / 4,
                               host_watchdog_s=heartbeat_timeout_s, command_timeout_s=2.0, connect_timeout_s=60.0)
    gait = default_registry().factory("gaits", "trot")()
    plant = UPedHardwarePlant(settings, link=link)
    specs = plant.parameters() + list(gait.parameters())
    values_si = {s.name: s.initial * s.si_per_unit for s in specs}
    # What the record says of each block, not the block's signals (they would be the growth measured).
    records: list[tuple[int, bool, bool, str, bool | None]] = []  # block, valid, finite distance, reason, ack
    unprovoked: list[str] = []  # link faults on a connection whose proxy did nothing
    baseline = None
    start = time.monotonic()
    resets = itertools.count(seed)
    plant.reset(next(resets))
    for block in range(1, blocks + 1):
        injected = len(link.injected)
        try:
            record = plant.run_block(gait, values_si, strides)
        except LinkFault as fault:  # latched: record it, then the operator resumes
            record = fault.record
            if len(link.injected) == injected:
                unprovoked.append(record.invalid_reason)
            if baseline is None:  # the first session is over and closed: imports and caches are in
                baseline = (block, resident_kib(), open_fds())
            plant.clear_fault()
            plant.reset(next(resets))
        faulted = "safe_state_sent" in record.extras
        acknowledged = record.extras["safe_state_acknowledged"] == 1.0 if faulted else None
        records.append((block, record.valid, math.isfinite(record.forward_distance_m), record.invalid_reason,
                        acknowledged))
        if block % 1000 == 0:
            print(f"block {block}: {resident_kib()} KiB resident, {open_fds()} fds, "
                  f"{(time.monotonic() - start) / block * 1e3:.1f} ms per block", flush=True)
    plant.close()
    elapsed = time.monotonic() - start
    end = (blocks, resident_kib(), open_fds())
    faulted = [r for r in records if r[4] is not None]
    acknowledged = sum(r[4] for r in faulted)
    fell = [r for r in records if not r[1] and r[4] is None]
    print(f"{blocks} blocks of {strides} stride(s) in {elapsed:.0f} s ({elapsed / blocks * 1e3:.1f} ms per block); "
          f"{len(link.injected)} faults injected, {len(faulted)} faulted blocks recorded "
          f"({acknowledged} with the safe state acknowledged), {len(fell)} invalid blocks of the robot's own")
    for reason, count in Counter(reason.split(";")[0][:90] for reason in unprovoked).most_common():
        print(f"  unprovoked link fault x {count}: {reason}")
    for block, _, _, reason, _ in (r for r in faulted if not r[4]):
        print(f"  block {block}, safe state not acknowledged: {reason[:160]}")
    kinds = sorted({f.action for f in link.injected})
    print(f"fault kinds: {', '.join(kinds)}")
    if baseline is None:
        print("no fault was injected: too few blocks for --fault-every")
        return False
    growth = (end[1] - baseline[1]) / baseline[1]
    print(f"resident memory {baseline[1]} KiB at block {baseline[0]} -> {end[1]} KiB at block {end[0]} "
          f"({growth:+.1%}); open file descriptors {baseline[2]} -> {end[2]}")
    checks = {
        "resident memory grows by less than 10 %": growth < 0.10,
        "no file descriptor left open": end[2] <= baseline[2],
        "every block once in the record": [r[0] for r in records] == list(range(1, blocks + 1)),
        "every fault injected recorded": len(faulted) == len(link.injected) + len(unprovoked),
        "every faulted block names its reason": all(r[3] for r in faulted),
        "every valid block has a finite distance": all(r[2] for r in records if r[1]),
    }
    for check, ok in checks.items():
        print(f"{'ok  ' if ok else 'FAIL'} {check}")
    return all(checks.values())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=20_000)
    parser.add_argument("--fault-every", type=int, default=500, help="blocks per connection before its fault")
    parser.add_argument("--strides", type=int, default=1, help="strides per block")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--heartbeat-timeout", type=float, default=0.5,
                        help="the plant's heartbeat_timeout_s (s); 0.5 is its default")
    args = parser.parse_args(argv)
    if args.blocks < 1 or args.fault_every < 1 or args.strides < 1:
        parser.error("--blocks, --fault-every and --strides must be at least 1")
    if not 0 < args.heartbeat_timeout < 60:
        parser.error("--heartbeat-timeout must be in (0, 60) s")
    ok = soak(args.blocks, args.fault_every, args.strides, args.seed, args.heartbeat_timeout)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
