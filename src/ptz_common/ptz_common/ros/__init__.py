"""Symmetric converters between ptz_common's plain objects and ROS messages.

The only modules outside the Node files that import message types. Each pair
``x_to_msg`` / ``x_from_msg`` round-trips the fields the cores use; a message that cannot be
converted raises ``MessageError`` naming the field. ``spin`` holds the clean-shutdown
``init`` / ``spin`` every node process uses instead of rclpy's signal handling.
"""


class MessageError(ValueError):
    """A message that cannot be converted; the text names the bad field."""
