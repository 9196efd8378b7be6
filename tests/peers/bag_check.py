"""Decodes a rosbag2 MCAP bag with two readers no one in farsight wrote and prints both as JSON.

Usage: bag_check.py BAG_DIR

Output: {"rosbags": [...], "mcap_ros2": [...]}, each a list of
{"topic", "type", "log_time", "publish_time", "message"} in file order. Floats keep full precision
(float32 values are widened exactly to double); a NaN becomes null (ROS messages have no nulls);
byte arrays become lists of ints.
"""

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader


def plain(value):
    """A decoded message as JSON-ready Python values."""
    if isinstance(value, float):
        return None if math.isnan(value) else value
    if isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, np.ndarray):
        return [plain(x) for x in value.tolist()]
    if isinstance(value, np.generic):
        return plain(value.item())
    if isinstance(value, (list, tuple)):
        return [plain(x) for x in value]
    if hasattr(value, "__slots__"):  # mcap_ros2 dynamic classes
        return {name: plain(getattr(value, name)) for name in value.__slots__}
    if dataclasses.is_dataclass(value):  # rosbags typestore classes; fields() leaves out the constants
        return {
            field.name: plain(getattr(value, field.name))
            for field in dataclasses.fields(value)
            if field.name != "__msgtype__"
        }
    raise TypeError(f"cannot convert {type(value)!r}")


def with_rosbags(bag: Path):
    out = []
    # No default typestore: the types come from the bag's own ros2msg schemas.
    with AnyReader([bag]) as reader:
        for conn, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            out.append(
                {
                    "topic": conn.topic,
                    "type": conn.msgtype,
                    "log_time": timestamp,
                    "message": plain(msg),
                }
            )
    return out


def with_mcap_ros2(bag: Path):
    out = []
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            if reader.get_header().profile != "ros2":
                raise SystemExit(f"{path}: profile is not ros2")
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
                out.append(
                    {
                        "topic": channel.topic,
                        "type": schema.name,
                        "log_time": message.log_time,
                        "publish_time": message.publish_time,
                        "message": plain(decoded),
                    }
                )
    return out


def main():
    bag = Path(sys.argv[1])
    result = {"rosbags": with_rosbags(bag), "mcap_ros2": with_mcap_ros2(bag)}
    json.dump(result, sys.stdout, allow_nan=False)


if __name__ == "__main__":
    main()
