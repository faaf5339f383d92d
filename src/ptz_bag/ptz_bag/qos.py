"""QoS as bags store it (rosbags' ``Qos``), and the rules record and play apply to it.

A rosbag2 connection records the QoS *offered* by every publisher the recorder saw, one profile
each. rosbags' enums carry the rmw values (RELIABLE = 1, TRANSIENT_LOCAL = 1, ...), so the
rclpy converters in ``ros/qos.py`` map them by value.

The rules mirror ``ros2 bag`` (rosbag2_transport's ``Rosbag2QoS``):

- recording subscribes with the strictest QoS every publisher satisfies: reliable only if all
  offer reliable, transient local only if all offer transient local (a reliable reader cannot
  match a best-effort writer; a transient-local reader cannot match a volatile one);
- playing offers what was recorded when the publishers agreed; when they did not, reliable
  (a reliable writer serves both kinds of reader) and transient local only if all were.
"""
from __future__ import annotations

from collections.abc import Sequence

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)

# rmw's "infinite" duration, as Jazzy writes it in metadata.yaml (sec 9223372036, nsec 854775807).
INFINITE_NS = 2**63 - 1


def qos_time(ns: int) -> QosTime:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return QosTime(sec, nsec)


def time_ns(value: QosTime) -> int:
    return value.sec * 1_000_000_000 + value.nsec


def make_qos(reliability: QosReliability = QosReliability.RELIABLE,
             durability: QosDurability = QosDurability.VOLATILE,
             history: QosHistory = QosHistory.KEEP_LAST, depth: int = 10,
             deadline_ns: int = INFINITE_NS, lifespan_ns: int = INFINITE_NS,
             liveliness: QosLiveliness = QosLiveliness.AUTOMATIC,
             lease_ns: int = INFINITE_NS, avoid_ros_namespace_conventions: bool = False) -> Qos:
    """A profile with ROS 2's defaults (reliable, volatile, keep last 10, infinite times)."""
    return Qos(history, int(depth), reliability, durability, qos_time(deadline_ns),
               qos_time(lifespan_ns), liveliness, qos_time(lease_ns),
               bool(avoid_ros_namespace_conventions))


def request_for_offers(offers: Sequence[Qos]) -> tuple[QosReliability, QosDurability]:
    """(reliability, durability) a recorder subscribes with to hear every offering publisher."""
    if not offers:
        return QosReliability.RELIABLE, QosDurability.VOLATILE
    reliable = all(q.reliability == QosReliability.RELIABLE for q in offers)
    latched = all(q.durability == QosDurability.TRANSIENT_LOCAL for q in offers)
    return (QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
            QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE)


def offer_for_playback(recorded: Sequence[Qos]) -> tuple[QosReliability, QosDurability]:
    """(reliability, durability) a player publishes a recorded topic with.

    Unknown or system-default values (a bag from another tool) count as ROS 2's defaults,
    reliable and volatile.
    """
    if not recorded:
        return QosReliability.RELIABLE, QosDurability.VOLATILE
    best_effort = all(q.reliability == QosReliability.BEST_EFFORT for q in recorded)
    latched = all(q.durability == QosDurability.TRANSIENT_LOCAL for q in recorded)
    return (QosReliability.BEST_EFFORT if best_effort else QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE)


def agree(profiles: Sequence[Qos]) -> bool:
    """Whether every profile has the same reliability and durability."""
    return len({(q.reliability, q.durability) for q in profiles}) <= 1


def describe(reliability: QosReliability, durability: QosDurability) -> str:
    return f'{reliability.name.lower()}/{durability.name.lower()}'
