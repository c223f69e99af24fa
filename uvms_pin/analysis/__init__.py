"""Judgements on a system or a run: :mod:`.feasibility`
(can the actuators hold it, before a run), :mod:`.goals` (a config's goals, after it) and
:mod:`.metrics` (the numbers of summary.json).
"""
