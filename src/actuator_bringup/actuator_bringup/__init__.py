"""Experiments end to end: scenarios, Fast DDS profile, bag recording and replay, metrics and plots."""
