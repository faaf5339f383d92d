"""Local Executor Agent: detector backends, appearance features, the (action type, duration) policy and its training, and lea_node."""
