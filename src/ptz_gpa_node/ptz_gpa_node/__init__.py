"""Global Planner Agent: target association, camera-target graph, GNN layers, DQN training, evaluation and gpa_node."""
