"""The Vision Module: grounds a lifted skill's keypoints and axes in an RGB-D observation."""
