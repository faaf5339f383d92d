"""ptz_viz: pictures of the system. Camera mosaics and top-down maps of an episode, from the
fast simulator or a recorded bag (ROS-free core), the live RViz view (viz_node) and a Foxglove
WebSocket server that needs no ROS install (foxglove_server)."""
