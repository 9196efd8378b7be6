"""CDR peer: decodes farsight's CDR bytes with the rosbags typestore built from farsight's own .msg text.

stdin: {"samples": [{"type": "pkg/msg/Name", "schema": "<ros2msg text with dependencies>", "cdr": "<hex>"}]}
stdout: [{"type": ..., "identical": <re-encoding gives the same bytes>, "value": <decoded message>}]
"""
import json
import sys

from rosbags.typesys import Stores, get_typestore, get_types_from_msg

from ros_json import plain


def main():
    request = json.load(sys.stdin)
    results = []
    for sample in request["samples"]:
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(sample["schema"], sample["type"]))
        raw = bytes.fromhex(sample["cdr"])
        msg = store.deserialize_cdr(raw, sample["type"])
        again = bytes(store.serialize_cdr(msg, sample["type"]))
        results.append({"type": sample["type"], "identical": again == raw, "value": plain(msg),
                        "reencoded": again.hex() if again != raw else None})
    json.dump(results, sys.stdout)


if __name__ == "__main__":
    main()
