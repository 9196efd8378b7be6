"""A real ROS 2 clock source (rclpy on rmw_fastrtps_cpp, as `ros2 bag play --clock` or a simulator is): publishes
rosgraph_msgs/Clock on /clock with rclpy's clock QoS, starting at --start-s and advancing 0.1 s every 0.1 s of
wall time, for --seconds; meanwhile it listens to /diagnostics. Prints one JSON object: the simulated time span it
published and how many /diagnostics arrays it heard."""

import argparse
import json

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--start-s", type=float, required=True)
    parser.add_argument("--seconds", type=float, required=True)
    args = parser.parse_args()

    rclpy.init()
    node = rclpy.create_node("rclpy_clock")
    # rclcpp's ClockQoS and rclpy's TimeSource: keep last 1, best effort.
    clock_pub = node.create_publisher(
        Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    heard = {"diagnostics": 0}

    def on_diagnostics(_msg):
        heard["diagnostics"] += 1

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)

    ticks = int(args.seconds / 0.1)
    state = {"tick": 0}

    def publish():
        t = args.start_s + 0.1 * state["tick"]
        sec = int(t)
        clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=int(round((t - sec) * 1e9)))))
        state["tick"] += 1

    node.create_timer(0.1, publish)
    while state["tick"] < ticks:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(
        json.dumps(
            {
                "published_s": [args.start_s, args.start_s + 0.1 * (ticks - 1)],
                "diagnostics_heard": heard["diagnostics"],
            }
        )
    )
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
