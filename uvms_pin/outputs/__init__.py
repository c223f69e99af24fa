"""What a run leaves behind: :mod:`.plots` (the paper's
Figs 5-9), :mod:`.viz` (meshcat replay) and :mod:`.run_report` (results, figures,
summary.json and replay written together).
"""
