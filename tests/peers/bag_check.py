"""Decodes a rosbag2 MCAP bag with two readers no one in farsight wrote and prints both as JSON.

Usage: bag_check.py BAG_DIR

Output: {"rosbags": [...], "mcap_ros2": [...]}, each a list of
{"topic", "type", "log_time", "publish_time" (mcap_ros2 only), "message"} in log-time order, the messages
as ros_json.plain makes them (full-precision floats, NaN as "NaN", byte arrays as lists of ints).
"""

import json
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from ros_json import plain


def with_rosbags(bag: Path):
    # No default typestore: AnyReader builds the types from the bag's own ros2msg schemas.
    with AnyReader([bag]) as reader:
        return [
            {
                "topic": conn.topic,
                "type": conn.msgtype,
                "log_time": timestamp,
                "message": plain(reader.deserialize(raw, conn.msgtype)),
            }
            for conn, timestamp, raw in reader.messages()
        ]


def with_mcap_ros2(bag: Path):
    out = []
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            if reader.get_header().profile != "ros2":
                raise SystemExit(f"{path}: MCAP profile is not ros2")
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
    json.dump({"rosbags": with_rosbags(bag), "mcap_ros2": with_mcap_ros2(bag)}, sys.stdout, allow_nan=False)


if __name__ == "__main__":
    main()
