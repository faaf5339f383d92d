"""ptz_lab: the ROS-free research lab of PTZ-HRL.

Everything that needs several runtime packages together lives here and imports their cores
directly, never through DDS: the Gymnasium envs (``sim_env``, ``lea_env``), the one LEA-on-World
scheduler (``lea_on_world``), the GPA's option-level and flat envs (``option_env``,
``flat_env``), the trainers (``train_lea``, ``train_lea_pdqn``, ``train_gpa``, ``train_maddpg``,
with ``train_common``, ``replay``, ``curves``), the baselines, MADDPG, the oracle, the ceilings,
the metrics and the evaluations (``evaluate``, ``eval_lea``, ``association_eval``,
``stream_record``). No module imports rclpy or a message package.
"""
