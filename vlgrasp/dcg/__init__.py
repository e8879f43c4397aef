"""Distributed Correspondence Graph grounders: the referring DCG, DCG-UPUP-Away (unknown and
hypothetical groundings, symbols learnt online) and the corrections DCG (a correction grounded
with the prior command as context), over one factor-graph core (`core`), with the corpora
they train on (`corpora`) and the shipped, cached grounders (`build`)."""
