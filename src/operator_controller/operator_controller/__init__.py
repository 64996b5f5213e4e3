"""Operator-based nonlinear controller (robust right coprime factorization, Bezout identity, PI tracking) and its ROS 2 node."""
