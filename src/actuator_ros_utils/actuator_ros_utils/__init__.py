"""Shared ROS glue for the actuator nodes (parameter specs, QoS, CLI help)."""
