"""A line-following baseline for the C1 challenges of the line years (RMI 2022/23 and 2023/24).

``LineFollower`` (``make_policy(env)``) is a PD controller on the 7-element line sensor with
corner pivots and right-first junctions; ``python -m baselines.line.run`` measures it.
"""

from .controller import LineFollower, LineGains, make_policy

__all__ = ["LineFollower", "LineGains", "make_policy"]
