"""The rclpy node: the mission tree over ROS 2 topics (rclpy imported here only, lazily).

Subscriptions are raw (CDR bytes) and only hand their bytes to `Ros2Ports.on_message`, in a
reentrant callback group, so they keep caching while a tick runs; a timer at tick_rate_hz
ticks the tree (mutually exclusive group) and publishes maps, markers and the tree
snapshot. Messages are built with the rosbags typestore and published as CDR bytes.
Not run against a ROS 2 installation here (none on the development machine).
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mission.backends.ros2 import conversions as conv
from mission.backends.ros2.errors import Ros2Error
from mission.backends.ros2.ports import NodeParams, Ros2Ports, publications, subscriptions

if TYPE_CHECKING:
    from trees.exploration import TreeParams

ROS2_MISSING = (
    "rclpy is not importable: install ROS 2 Humble or Jazzy (e.g. apt install "
    "ros-humble-ros-base) and `source /opt/ros/<distro>/setup.bash` in this shell"
)


def ros2_missing() -> str | None:
    """None when rclpy imports, else the one line saying what to install or source."""
    try:
        import rclpy  # noqa: F401
    except ImportError:
        return ROS2_MISSING
    return None


def message_class(msgtype: str) -> Any:
    """The rclpy message class of 'pkg/msg/Name' (e.g. sensor_msgs.msg.Image)."""
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def run_node(
    params: NodeParams, tree_params: TreeParams, node_name: str = "semantic_explorer"
) -> int:
    """Run the mission tree (built with `tree_params`) on ROS 2 until it ends or Ctrl-C;
    returns an exit code. Raises ImportError when rclpy is not importable."""
    import py_trees
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data

    from behaviours.early_views import EarlyViewClassifier
    from mission.outputs import MissionOutputs, mission_log
    from mission.recording import Recorders
    from perception.classifier.classifier import PlaceClassifier
    from perception.classifier.shipped_model import shipped_model_path
    from trees.exploration import create_exploration_tree

    rclpy.init()
    node = Node(node_name)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = {
        topic: node.create_publisher(
            message_class(msgtype),
            topic,
            latched if topic in (params.topics.map, params.topics.semantic_map) else 10,
        )
        for topic, msgtype in publications(params).items()
    }

    def publish(topic: str, msgtype: str, msg: Any) -> None:
        pubs[topic].publish(conv.to_cdr(msg, msgtype))

    def now_s() -> float:
        return float(node.get_clock().now().nanoseconds) * 1e-9

    ports = Ros2Ports(params, publish, now_s)
    sensors = ReentrantCallbackGroup()
    for topic, msgtype in subscriptions(params).items():
        qos = qos_profile_sensor_data if msgtype == conv.IMAGE else 10
        node.create_subscription(
            message_class(msgtype),
            topic,
            lambda data, topic=topic: ports.on_message(topic, data),
            qos,
            callback_group=sensors,
            raw=True,
        )
    out_dir = Path(params.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    outputs = MissionOutputs(out_dir, mission_log(out_dir, "ros2"))
    classifier = EarlyViewClassifier(
        PlaceClassifier(params.model or shipped_model_path(), runtime="onnx")
    )
    tree = py_trees.trees.BehaviourTree(create_exploration_tree(tree_params))
    tree.setup(
        robot=ports.robot_ports(),
        classifier=classifier,
        view_listener=classifier,
        recorder=Recorders(outputs, ports),
    )
    state = {"done": False, "code": 0}

    def tick() -> None:
        if state["done"]:
            return
        missing = ports.missing()
        if missing:
            node.get_logger().info(f"waiting for {', '.join(missing)}", throttle_duration_sec=5.0)
            return
        try:
            tree.tick()
        except (Ros2Error, RuntimeError, ValueError) as err:
            ports.stop()
            node.get_logger().error(f"mission stopped: {err}")
            state.update(done=True, code=1)
            return
        ports.publish_tick(py_trees.blackboard.Blackboard.storage, tree.root)
        status = tree.root.status
        if status in (py_trees.common.Status.SUCCESS, py_trees.common.Status.FAILURE):
            ports.stop()
            node.get_logger().info(f"mission ended: {status.value}")
            state.update(done=True, code=0 if status == py_trees.common.Status.SUCCESS else 1)

    node.create_timer(
        1.0 / params.tick_rate_hz, tick, callback_group=MutuallyExclusiveCallbackGroup()
    )
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    try:
        while rclpy.ok() and not state["done"]:
            executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        state["code"] = 130
    finally:
        ports.stop()
        outputs.mission_finished(dict(py_trees.blackboard.Blackboard.storage))
        classifier.close()
        node.destroy_node()
        rclpy.try_shutdown()
    return int(state["code"])
