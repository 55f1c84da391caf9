"""Independent Zenoh peer for murmur-bridge's tests: Python eclipse-zenoh, speaking the
zenoh-bridge-ros2dds conventions (key = ROS name without the leading slash, payload = CDR with
the 4-byte header, no attachment).

  echo     --connect EP --key KEYEXPR             print each sample (key, hex payload)
  command  --connect EP --ns NS --vn V --ve V [--rate HZ] [--announce]
                                                  publish a ReferenceState (Cyclone's serializer)
  put-raw  --connect EP --key KEY --hex HEX [--count N]   put raw bytes

Every mode takes --config FILE (a Zenoh JSON5 config, e.g. TLS certificates) and
--session-mode peer|client.

Prints one JSON object per line on stdout ({"ready": true} once set up). Runs until killed
(put-raw exits after sending).
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from freyja_idl import Header, ReferenceState, Time  # noqa: E402

import zenoh  # noqa: E402


def emit(obj):
    print(json.dumps(obj), flush=True)


def open_session(args):
    # A config file (TLS certificates) is the base; the keys below are set over it.
    conf = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    conf.insert_json5("mode", json.dumps(args.mode))
    conf.insert_json5("connect/endpoints", json.dumps([args.connect]))
    conf.insert_json5("listen/endpoints", "[]")
    conf.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(conf)


def run_echo(args, s):
    def on_sample(sample):
        emit({"key": str(sample.key_expr), "hex": sample.payload.to_bytes().hex(),
              "attachment": sample.attachment is not None, "t": time.time()})
    s.declare_subscriber(args.key, on_sample)
    emit({"ready": True})
    while True:
        time.sleep(1)


def run_command(args, s):
    # Keep the token referenced: a collected token is undeclared (which reads as link loss).
    token = s.liveliness().declare_token(f"murmur/console/py{os.getpid()}") if args.announce else None
    key = f"{args.ns}/reference_state"
    emit({"ready": True})
    n = 0
    while True:
        t = time.time()
        msg = ReferenceState(header=Header(stamp=Time(sec=int(t), nanosec=int((t % 1) * 1e9)), frame_id="map"),
                             vn=args.vn, ve=args.ve)
        s.put(key, msg.serialize())
        n += 1
        emit({"sent": n, "announced": token is not None})
        time.sleep(1.0 / args.rate)


def run_put_raw(args, s):
    time.sleep(0.5)  # let the session's routes settle
    for i in range(args.count):
        s.put(args.key, bytes.fromhex(args.hex))
        time.sleep(0.05)
    emit({"done": args.count})
    time.sleep(0.5)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["echo", "command", "put-raw"])
    ap.add_argument("--connect", required=True)
    ap.add_argument("--session-mode", dest="mode_", default="peer", choices=["peer", "client"])
    ap.add_argument("--key")
    ap.add_argument("--ns")
    ap.add_argument("--vn", type=float, default=0.0)
    ap.add_argument("--ve", type=float, default=0.0)
    ap.add_argument("--rate", type=float, default=2.0)
    ap.add_argument("--announce", action="store_true")
    ap.add_argument("--hex", default="")
    ap.add_argument("--count", type=int, default=1)
    ap.add_argument("--config", help="a Zenoh config file (JSON5), e.g. TLS certificates")
    args = ap.parse_args()
    args.mode, args.action = args.mode_, args.mode
    s = open_session(args)
    {"echo": run_echo, "command": run_command, "put-raw": run_put_raw}[args.action](args, s)


if __name__ == "__main__":
    main()
