"""ptz_bag: MCAP rosbag2 recording and playback on rosbags.

ROS-free core: ``typestore`` (Jazzy + ptz_interfaces), ``bag_io`` (BagWriter, BagReader,
read_messages), ``qos`` (what record subscribes with and play offers), ``playback`` (timing),
``options`` (command lines). ``ros/`` converts QoS and resolves message classes for the two
thin nodes, ``record_node`` and ``play_node``.
"""
