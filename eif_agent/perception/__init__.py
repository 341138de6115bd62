"""Perception: pixel features and dynamic region attention."""
