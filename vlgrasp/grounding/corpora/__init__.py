"""Builders of the grounding corpora in data/corpora/ (`python -m vlgrasp.grounding.corpora`)."""
