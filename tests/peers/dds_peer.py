"""Cyclone DDS peer: what an rclpy node on rmw_cyclonedds_cpp sees of farsight's topics.

Types come from farsight's .msg text, parsed by the `rosbags` typestore (not by farsight) and declared to
Cyclone under their ROS 2 DDS names (`pkg::msg::dds_::Name_`); topics are `rt/<topic>`, reliable, keep last 10.

  dds_peer.py sub TYPE TOPIC SCHEMA_FILE --timeout S
      waits for one sample, prints {"cdr_sha256", "cdr_len", "summary"} of Cyclone's own re-serialisation
  dds_peer.py pub TYPE TOPIC SCHEMA_FILE CDR_FILE --timeout S
      decodes CDR_FILE with Cyclone's types and publishes it every 50 ms until killed or the timeout
"""
import argparse
import hashlib
import json
import os
import sys
import time

from rosbags.typesys import get_types_from_msg
from rosbags.typesys.base import Nodetype

os.environ.setdefault("CYCLONEDDS_URI", """<CycloneDDS><Domain Id="any">
  <General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
    <Peers><Peer Address="127.0.0.1"/></Peers></Discovery>
  <Internal><SocketReceiveBufferSize min="4MB"/></Internal>
</Domain></CycloneDDS>""")

from cyclonedds.core import Policy, Qos  # noqa: E402  (CYCLONEDDS_URI must be set first)
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import make_idl_struct, types  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

BASE = {
    "bool": bool, "byte": types.byte, "char": types.char, "int8": types.int8, "uint8": types.uint8,
    "int16": types.int16, "uint16": types.uint16, "int32": types.int32, "uint32": types.uint32,
    "int64": types.int64, "uint64": types.uint64, "float32": types.float32, "float64": types.float64,
    "string": str,
}


def cyclone_types(schema, root):
    """Cyclone IdlStruct classes for `root` and its dependencies, from rosbags' reading of the schema."""
    parsed = get_types_from_msg(schema, root)
    made = {}

    def element(node):
        kind, detail = node
        if kind == Nodetype.BASE:
            return BASE[detail[0]]
        if kind == Nodetype.NAME:
            return struct(detail)
        raise ValueError(f"unexpected node {node}")

    def field_type(desc):
        kind, detail = desc
        if kind == Nodetype.ARRAY:
            return types.array[element(detail[0]), detail[1]]
        if kind == Nodetype.SEQUENCE:
            return types.sequence[element(detail[0])]
        return element(desc)

    def struct(name):
        if name not in made:
            pkg, _, short = name.split("/")
            _, fields = parsed[name]
            made[name] = make_idl_struct(short, f"{pkg}::msg::dds_::{short}_",
                                         {fname: field_type(desc) for fname, desc in fields})
        return made[name]

    return struct(root)


def ros_qos():
    return Qos(Policy.Reliability.Reliable(max_blocking_time=100_000_000), Policy.History.KeepLast(10),
               Policy.Durability.Volatile)


def summary(msg):
    """Small fields as JSON-able values; long arrays as their length."""
    out = {}
    for name in msg.__dataclass_fields__:
        value = getattr(msg, name)
        if isinstance(value, (list, bytes)) and len(value) > 16:
            out[name] = {"len": len(value)}
        elif hasattr(value, "__dataclass_fields__"):
            out[name] = summary(value)
        else:
            out[name] = list(value) if isinstance(value, bytes) else value
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("role", choices=["sub", "pub"])
    parser.add_argument("type")
    parser.add_argument("topic")
    parser.add_argument("schema_file")
    parser.add_argument("cdr_file", nargs="?")
    parser.add_argument("--timeout", type=float, default=30.0)
    args = parser.parse_args()

    cls = cyclone_types(open(args.schema_file).read(), args.type)
    participant = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    topic = Topic(participant, "rt" + args.topic, cls, qos=ros_qos())
    deadline = time.monotonic() + args.timeout

    if args.role == "sub":
        reader = DataReader(participant, topic, qos=ros_qos())
        while time.monotonic() < deadline:
            for sample in reader.take(N=1):
                raw = sample.serialize(use_version_2=False)
                print(json.dumps({"cdr_sha256": hashlib.sha256(raw).hexdigest(), "cdr_len": len(raw),
                                  "summary": summary(sample)}), flush=True)
                return 0
            time.sleep(0.01)
        print(f"dds_peer: no {args.type} on rt{args.topic} within {args.timeout} s", file=sys.stderr)
        return 1

    msg = cls.deserialize(open(args.cdr_file, "rb").read())
    writer = DataWriter(participant, topic, qos=ros_qos())
    while time.monotonic() < deadline:
        writer.write(msg)
        time.sleep(0.05)
    return 0


if __name__ == "__main__":
    sys.exit(main())
