"""Simulated pneumatic bending actuator for tests and design without hardware.

Regulator lag, tube delay, dead zone and bending dynamics (`dynamics`), a
headless closed-loop runner (`closed_loop`), step metrics (`metrics`) and a
rendered camera (`camera`), all pure Python; `plant_node` is the ROS 2 node.
"""
