"""A ROS 2 user's driver and camera against the nodes: rclpy on rmw_fastrtps_cpp publishes the graph's
standard-typed inputs — odometry (20 Hz), a goal (1 Hz) and camera frames with their CameraInfo (5 Hz) — with
the QoS the README documents, for --seconds, and listens to /frontier/waypoint, /radio/features and
/diagnostics.

Prints one JSON object: the newest waypoint (frame, x, y) and how many came, the newest FeatureMap decoded as the
README's snippet does, and the newest /diagnostics status per name (level, message, values)."""

import argparse
import json
import math
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from farsight_msgs.msg import FeatureMap
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image

from rclpy_graph import features

WIDTH, HEIGHT = 512, 272


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seconds", type=float, required=True)
    parser.add_argument("--pose", type=float, nargs=3, required=True, metavar=("X", "Y", "YAW"))
    parser.add_argument("--goal", type=float, nargs=2, required=True, metavar=("X", "Y"))
    args = parser.parse_args()

    rclpy.init()
    node = rclpy.create_node("rclpy_inputs")
    odom_pub = node.create_publisher(Odometry, "/odom", qos_profile_sensor_data)
    goal_pub = node.create_publisher(PoseStamped, "/goal_pose", 10)
    image_pub = node.create_publisher(Image, "/camera/image_raw", qos_profile_sensor_data)
    info_pub = node.create_publisher(CameraInfo, "/camera/camera_info", qos_profile_sensor_data)

    out = {"waypoints": 0, "waypoint": None, "features": None, "diagnostics": {}}

    def on_features(msg):
        out["features"] = features(msg)

    def on_waypoint(msg):
        out["waypoints"] += 1
        out["waypoint"] = {"frame_id": msg.header.frame_id, "x": msg.pose.position.x,
                           "y": msg.pose.position.y}

    def on_diagnostics(msg):
        for s in msg.status:
            out["diagnostics"][s.name] = {"level": int.from_bytes(s.level, "little")
                                          if isinstance(s.level, bytes) else int(s.level),
                                          "message": s.message,
                                          "values": {kv.key: kv.value for kv in s.values}}

    node.create_subscription(PoseStamped, "/frontier/waypoint", on_waypoint,
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    node.create_subscription(FeatureMap, "/radio/features", on_features, qos_profile_sensor_data)

    x, y, yaw = args.pose
    rng = np.random.default_rng(0)
    pixels = rng.integers(0, 256, size=(HEIGHT, WIDTH, 3), dtype=np.uint8).tobytes()

    def odometry():
        msg = Odometry()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = "odom"
        msg.child_frame_id = "base_link"
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        odom_pub.publish(msg)

    def goal():
        msg = PoseStamped()
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.header.frame_id = "odom"
        msg.pose.position.x, msg.pose.position.y = args.goal
        msg.pose.orientation.w = 1.0
        goal_pub.publish(msg)

    def frame():
        stamp = node.get_clock().now().to_msg()
        image = Image(height=HEIGHT, width=WIDTH, encoding="rgb8", is_bigendian=0, step=3 * WIDTH,
                      data=pixels)
        image.header.stamp, image.header.frame_id = stamp, "camera_optical"
        info = CameraInfo(height=HEIGHT, width=WIDTH, distortion_model="plumb_bob",
                          d=[0.0] * 5,
                          k=[240.0, 0.0, WIDTH / 2, 0.0, 240.0, HEIGHT / 2, 0.0, 0.0, 1.0],
                          r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                          p=[240.0, 0.0, WIDTH / 2, 0.0, 0.0, 240.0, HEIGHT / 2, 0.0, 0.0, 0.0, 1.0, 0.0])
        info.header.stamp, info.header.frame_id = stamp, "camera_optical"
        info_pub.publish(info)
        image_pub.publish(image)

    node.create_timer(0.05, odometry)
    node.create_timer(1.0, goal)
    node.create_timer(0.2, frame)
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(out))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
