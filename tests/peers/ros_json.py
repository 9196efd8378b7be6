"""Turns decoded ROS messages (rosbags dataclasses, mcap_ros2 objects, numpy arrays) into plain JSON values.

NaN and infinities become the strings "NaN", "inf", "-inf" so that JSON can carry them; the Rust side
writes them the same way.
"""
import dataclasses
import math

import numpy as np


def plain(value):
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (np.floating, float)):
        value = float(value)
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return value
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    if dataclasses.is_dataclass(value):
        # ROS field names are lower case and constants upper case; types built from .msg text at run time
        # carry their constants (e.g. NavSatStatus.STATUS_FIX) as dataclass fields.
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name != "__msgtype__" and not f.name.isupper()}
    slots = getattr(value, "__slots__", None)
    if slots is not None:
        return {name: plain(getattr(value, name)) for name in slots}
    raise TypeError(f"cannot turn {type(value)} into JSON")
