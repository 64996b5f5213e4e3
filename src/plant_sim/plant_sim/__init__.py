"""Simulated pneumatic bending actuator: regulator lag, tube delay, dead zone, bending dynamics and a rendered camera."""
