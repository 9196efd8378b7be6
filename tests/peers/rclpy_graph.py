"""A ROS 2 user's tool against the running graph: rclpy on rmw_fastrtps_cpp (Jazzy's default) subscribes to every
standard-typed topic the graph publishes, and to farsight_msgs' (built for rclpy by `cargo xtask setup`), with
the QoS the README documents, and reads every node's parameters
through rclpy's own parameter client (list, get, describe), then tries a change that a node must refuse.

Arguments: --seconds (how long to listen), --nodes (fully qualified names), --refuse NODE:NAME=VALUE (a set that
must be refused). Prints one JSON object: per topic how many messages and a few fields of the newest; per node
its parameters (name → value and type as rclpy reads them); the refused set's result."""

import argparse
import json
import time

import rclpy
import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from farsight_msgs.msg import CostMap, FeatureMap, HeadingScores
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, NavSatFix, PointCloud2

RELIABLE_LAST_1 = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT_LAST_1 = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)

def feature_values(m):
    """A FeatureMap's values as the README's rclpy snippet decodes them."""
    values = np.asarray(m.data, np.float32) if m.encoding == FeatureMap.ENCODING_FLOAT32 \
        else np.asarray(m.data_f16, np.uint16).view(np.float16).astype(np.float32)
    return values.reshape(m.channels, m.height, m.width)


def features(m):
    values = feature_values(m)
    return {"frame_id": m.header.frame_id, "model_id": m.model_id, "encoding": m.encoding,
            "shape": list(values.shape), "finite": bool(np.isfinite(values).all()),
            "std": float(values.std()), "camera_info_width": m.camera_info.width}


def heading_scores(m):
    scores = np.asarray(m.scores, np.float32)
    return {"frame_id": m.header.frame_id, "bins": len(scores), "angle_min": m.angle_min,
            "angle_increment": m.angle_increment, "in_view": int(np.isfinite(scores).sum()),
            "max": float(np.nanmax(scores)) if np.isfinite(scores).any() else None}


def cost_map(m):
    cost = np.asarray(m.cost, np.float32)
    known = cost[np.isfinite(cost)]
    return {"frame_id": m.header.frame_id, "width": m.info.width, "height": m.info.height,
            "cells": len(cost), "known": len(known), "min": float(known.min()) if len(known) else None,
            "max": float(known.max()) if len(known) else None}


# topic: (type, QoS as the README's topic table gives it, fields of the newest message to report)
TOPICS = {
    "/camera/image_raw": (Image, qos_profile_sensor_data,
                          lambda m: {"frame_id": m.header.frame_id, "encoding": m.encoding,
                                     "width": m.width, "height": m.height, "bytes": len(m.data)}),
    "/camera/camera_info": (CameraInfo, qos_profile_sensor_data,
                            lambda m: {"frame_id": m.header.frame_id, "width": m.width, "fx": m.k[0]}),
    "/lidar/points": (PointCloud2, qos_profile_sensor_data,
                      lambda m: {"frame_id": m.header.frame_id, "fields": [f.name for f in m.fields],
                                 "points": m.width * m.height}),
    "/imu/data": (Imu, qos_profile_sensor_data, lambda m: {"frame_id": m.header.frame_id}),
    "/odom": (Odometry, qos_profile_sensor_data,
              lambda m: {"frame_id": m.header.frame_id, "child_frame_id": m.child_frame_id,
                         "x": m.pose.pose.position.x, "y": m.pose.pose.position.y}),
    "/gps/fix": (NavSatFix, qos_profile_sensor_data,
                 lambda m: {"frame_id": m.header.frame_id, "latitude": m.latitude,
                            "longitude": m.longitude}),
    "/salon/occupancy": (OccupancyGrid, qos_profile_sensor_data,
                         lambda m: {"frame_id": m.header.frame_id, "width": m.info.width,
                                    "height": m.info.height, "resolution": m.info.resolution,
                                    "min": min(m.data), "max": max(m.data)}),
    "/affordance/heatmap": (Image, qos_profile_sensor_data,
                            lambda m: {"encoding": m.encoding, "width": m.width, "height": m.height}),
    "/frontier/waypoint": (PoseStamped, RELIABLE_LAST_1, lambda m: {"frame_id": m.header.frame_id}),
    "/mppi/path": (Path, 10, lambda m: {"frame_id": m.header.frame_id, "poses": len(m.poses)}),
    "/goal_pose": (PoseStamped, 10, lambda m: {"frame_id": m.header.frame_id,
                                               "x": m.pose.position.x, "y": m.pose.position.y}),
    "/diagnostics": (DiagnosticArray, 10, lambda m: {"names": sorted(s.name for s in m.status)}),
    "/clock": (Clock, BEST_EFFORT_LAST_1, lambda m: {"sec": m.clock.sec}),
    "/radio/features": (FeatureMap, qos_profile_sensor_data, features),
    "/affordance/heading_scores": (HeadingScores, 10, heading_scores),
    "/frontier/values": (HeadingScores, RELIABLE_LAST_1, heading_scores),
    "/salon/costmap": (CostMap, qos_profile_sensor_data, cost_map),
}

TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: "bool",
    ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BYTE_ARRAY: "byte_array",
    ParameterType.PARAMETER_BOOL_ARRAY: "bool_array",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer_array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array",
    ParameterType.PARAMETER_STRING_ARRAY: "string_array",
}


def wait(node, future, what, timeout_s=30.0):
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
    if not future.done():
        raise SystemExit(f"{what}: no answer within {timeout_s} s")
    return future.result()


def plain(value):
    value = parameter_value_to_python(value)
    return list(value) if isinstance(value, (list, tuple)) or hasattr(value, "tolist") else value


def parameters_of(node, fqn):
    client = AsyncParameterClient(node, fqn)
    if not client.wait_for_services(timeout_sec=30.0):
        raise SystemExit(f"{fqn}: its parameter services never appeared")
    names = sorted(wait(node, client.list_parameters(), f"{fqn} list_parameters").result.names)
    values = wait(node, client.get_parameters(names), f"{fqn} get_parameters").values
    descriptors = wait(node, client.describe_parameters(names),
                       f"{fqn} describe_parameters").descriptors
    return client, {
        name: {"value": plain(value), "type": TYPE_NAMES.get(value.type, str(value.type)),
               "described_type": TYPE_NAMES.get(d.type, str(d.type)), "described_name": d.name}
        for name, value, d in zip(names, values, descriptors)
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, required=True)
    parser.add_argument("--nodes", nargs="+", required=True)
    parser.add_argument("--refuse", required=True)
    args = parser.parse_args()

    rclpy.init()
    node = rclpy.create_node("rclpy_graph_probe")
    heard = {topic: {"count": 0} for topic in TOPICS}

    def listener(topic, fields):
        def on_message(msg):
            heard[topic]["count"] += 1
            heard[topic]["newest"] = fields(msg)
        return on_message

    for topic, (kind, qos, fields) in TOPICS.items():
        node.create_subscription(kind, topic, listener(topic, fields), qos)

    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.1)

    parameters = {}
    clients = {}
    for fqn in args.nodes:
        clients[fqn], parameters[fqn] = parameters_of(node, fqn)

    target, assignment = args.refuse.split(":", 1)
    name, value = assignment.split("=", 1)
    results = wait(node, clients[target].set_parameters([Parameter(name, value=float(value))]),
                   f"{target} set_parameters").results
    refused = {"successful": results[0].successful, "reason": results[0].reason}
    after = wait(node, clients[target].get_parameters([name]), f"{target} get_parameters")
    refused["value_after"] = plain(after.values[0])

    print(json.dumps({"topics": heard, "parameters": parameters, "refused": refused}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
