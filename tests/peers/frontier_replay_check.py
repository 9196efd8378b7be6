"""Reads a bag written by `frontier_selector replay` with rosbags' AnyReader and decodes each message twice:
with a typestore built from farsight's own .msg files (msgs/msg and msgs/std_defs) and with the types
AnyReader built from the schemas inside the bag.

Usage: frontier_replay_check.py BAG_DIR MSGS_DIR TOPIC...

Output: {"counts": {topic: messages}, "messages": [{"topic", "type", "log_time", "message", "schemas_agree"}]}
with the messages on the given TOPICs in log-time order, as ros_json.plain makes them (NaN as "NaN");
"message" is the .msg-file decoding, "schemas_agree" whether the bag's own schemas decode the same.
"""

import json
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from ros_json import plain


def typestore(msgs: Path):
    store = get_typestore(Stores.EMPTY)
    types = {}
    for path in sorted(msgs.glob("std_defs/*/*.msg")) + sorted(msgs.glob("msg/*.msg")):
        package = "farsight_msgs" if path.parent.name == "msg" else path.parent.name
        types.update(get_types_from_msg(path.read_text(), f"{package}/msg/{path.stem}"))
    store.register(types)
    return store


def main():
    bag, msgs, topics = Path(sys.argv[1]), Path(sys.argv[2]), set(sys.argv[3:])
    ours = typestore(msgs)
    messages = []
    with AnyReader([bag]) as reader:
        counts = {conn.topic: conn.msgcount for conn in reader.connections}
        wanted = [c for c in reader.connections if c.topic in topics]
        for conn, timestamp, raw in reader.messages(connections=wanted):
            message = plain(ours.deserialize_cdr(raw, conn.msgtype))
            messages.append({
                "topic": conn.topic,
                "type": conn.msgtype,
                "log_time": timestamp,
                "message": message,
                "schemas_agree": plain(reader.deserialize(raw, conn.msgtype)) == message,
            })
    json.dump({"counts": counts, "messages": messages}, sys.stdout, allow_nan=False)


if __name__ == "__main__":
    main()
