"""Independent DDS peer for murmur-bridge's interop tests: Python cyclonedds (bundling the Cyclone
DDS C library the robots run) speaking Freyja's topics with Freyja's QoS.

  state      --ns NS [--ns NS2] [--pos PN,PE ...] --domain D [--rate HZ]   publish CurrentState
  echo-ref   --ns NS [--ns NS2] --domain D                                 print each ReferenceState
  bad-state  --ns NS --domain D [--rate HZ]      publish a truncated CurrentState (bad CDR)

Prints one JSON object per line on stdout ({"ready": true} once set up). Runs until killed.
"""
import argparse
import json
import os
import sys
import time
from dataclasses import dataclass, field

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from freyja_idl import CurrentState, Header, ReferenceState, Time  # noqa: E402

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import uint8  # noqa: E402
import cyclonedds.idl.annotations as annotate  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
@annotate.final
class BadCurrentState(IdlStruct, typename="freyja_msgs::msg::dds_::CurrentState_"):
    """Same DDS type name as CurrentState, but only a header and one byte: a reader expecting
    CurrentState runs out of bytes."""
    header: Header = field(default_factory=Header)
    junk: uint8 = 7


FREYJA_QOS = Qos(
    Policy.Reliability.Reliable(duration(seconds=1)),
    Policy.Durability.Volatile,
    Policy.History.KeepLast(1),
)


def emit(obj):
    print(json.dumps(obj), flush=True)


def stamp():
    t = time.time()
    return Time(sec=int(t), nanosec=int((t % 1) * 1e9))


def topic(dp, ns, suffix, ty):
    return Topic(dp, f"rt/{ns}/{suffix}", ty, qos=FREYJA_QOS)


def run_state(args, dp):
    positions = [tuple(float(x) for x in p.split(",")) for p in (args.pos or [])]
    writers = []
    for i, ns in enumerate(args.ns):
        pn, pe = positions[i] if i < len(positions) else (0.0, 0.0)
        writers.append((ns, pn, pe, DataWriter(dp, topic(dp, ns, "current_state", CurrentState), qos=FREYJA_QOS)))
    emit({"ready": True})
    period = 1.0 / args.rate
    while True:
        for ns, pn, pe, w in writers:
            sv = [0.0] * 13
            sv[0], sv[1], sv[8], sv[12] = pn, pe, 0.25, period
            w.write(CurrentState(header=Header(stamp=stamp(), frame_id="map"), state_vector=sv, state_valid=1))
        time.sleep(period)


def run_bad_state(args, dp):
    w = DataWriter(dp, topic(dp, args.ns[0], "current_state", BadCurrentState), qos=FREYJA_QOS)
    emit({"ready": True})
    n = 0
    while True:
        w.write(BadCurrentState(header=Header(stamp=stamp(), frame_id="bad")))
        n += 1
        emit({"bad_sent": n})
        time.sleep(1.0 / args.rate)


def run_echo(args, dp):
    readers = [(ns, DataReader(dp, topic(dp, ns, "reference_state", ReferenceState), qos=FREYJA_QOS)) for ns in args.ns]
    emit({"ready": True})
    while True:
        got = False
        for ns, r in readers:
            for s in r.take(N=64):
                got = True
                emit({"ns": ns, "t": time.time(), "pn": s.pn, "pe": s.pe, "vn": s.vn, "ve": s.ve,
                      "yaw": s.yaw, "an": s.an, "ae": s.ae, "ad": s.ad, "pd": s.pd, "vd": s.vd})
        if not got:
            time.sleep(0.002)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["state", "echo-ref", "bad-state"])
    ap.add_argument("--ns", action="append", required=True)
    ap.add_argument("--pos", action="append")
    ap.add_argument("--domain", type=int, default=0)
    ap.add_argument("--rate", type=float, default=50.0)
    args = ap.parse_args()
    dp = DomainParticipant(args.domain)
    {"state": run_state, "echo-ref": run_echo, "bad-state": run_bad_state}[args.mode](args, dp)


if __name__ == "__main__":
    main()
