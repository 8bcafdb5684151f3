"""Files other tools open: the MJCF of the delta (:mod:`~delta_pin.export.mjcf`, needs no MuJoCo), a ROS 2
description package (:mod:`~delta_pin.export.ros2`) and rosbag2 recordings (:mod:`~delta_pin.export.recording`,
with the URDF's TF tree in :mod:`~delta_pin.export.tf_tree`; writing needs the ``ros`` extra).

Imports only the core (and :mod:`delta_pin.dynamics` where an export needs torques).
"""
