"""LG-TAP (000): grounding over a dynamic table-top's history with language-guided perception.

episodes (`recorder`, `table`, `person`, `detector`, `expressions`), perception and tracking
(`perception`, `tracking`), the three DCGs (`language`, `spaces`, `dcg`, `models`, `corpora`),
the loop and its baselines (`constraints`, `loop`) and the `vlgrasp ground --episode` command
(`command`).
"""
