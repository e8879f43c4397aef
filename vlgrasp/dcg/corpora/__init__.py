"""Builders of the grounding corpora in data/corpora/: referring, UPUP, corrections, and the
held-out splits written apart from training (`python -m vlgrasp.dcg.corpora`)."""
