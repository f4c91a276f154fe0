"""What can be known from an observation alone: point clouds, object masks, extents, labels.

Shared by the Vision Module and the heuristic agents; never reads simulator ground truth.
"""
