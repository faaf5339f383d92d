"""rclpy QoS <-> the rosbags ``Qos`` a bag records (same rmw enum values on both sides)."""
from __future__ import annotations

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
)

from ..qos import make_qos


def offered_qos(profile: QoSProfile) -> Qos:
    """What a discovered publisher offers, as the bag records it.

    Fast DDS does not announce history and depth, so those come back as unknown / 0, which is
    also what ``ros2 bag record`` writes for them.
    """
    return make_qos(
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        deadline_ns=_ns(profile.deadline),
        lifespan_ns=_ns(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        lease_ns=_ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def profile(reliability: QosReliability, durability: QosDurability, depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy(reliability.value),
                      durability=DurabilityPolicy(durability.value),
                      liveliness=LivelinessPolicy.AUTOMATIC)


def _ns(value) -> int:
    # 0 is rmw's "default", which for these durations means infinite.
    ns = value.nanoseconds if isinstance(value, Duration) else int(value)
    return ns if ns > 0 else 2**63 - 1
