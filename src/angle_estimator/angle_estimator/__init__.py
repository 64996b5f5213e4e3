"""Bending angle of the actuator from camera images (red tip marker, blue root marker)."""
