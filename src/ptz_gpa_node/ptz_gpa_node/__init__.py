"""Global Planner Agent: target association, camera-target graph, GNN layers, the planner (inference) and gpa_node; its training and evaluation live in ptz_lab."""
