"""Mapping: depth projection, the semantic feature map, frontiers, navigation.

This layer reads only what an agent observes (depth, instance ids, pose,
intrinsics, action results) — never the simulator's ground truth.
"""
