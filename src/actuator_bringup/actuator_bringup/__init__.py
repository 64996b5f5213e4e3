"""Experiments end to end: scenarios, Fast DDS profile, bags, metrics and plots."""
