"""LG-TAP: grounding over a dynamic table-top's recorded history with language-guided perception
— the episodes (`episodes`), perception and tracking (`perception`), the three DCGs and their
corpora (`language`), grounding constraints, spatial-temporal relations and the loop with its
baselines (`loop`)."""
