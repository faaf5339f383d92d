"""Local Executor Agent: detector backends, appearance features, the (action type, duration) policy (inference) and lea_node; its training and evaluation live in ptz_lab."""
