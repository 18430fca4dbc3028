"""The old name of :mod:`prolong.supervision.phases` (the mission-phase code): refused."""

raise ImportError(
    "prolong.supervision.mission is now prolong.supervision.phases (a mission's phases; "
    "whole missions are prolong.app.missions)"
)
