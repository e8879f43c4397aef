"""The appearance embedding of run-time teaching: the network, the rendered views it learns from,
its training (`python -m vlgrasp.teaching.appearance`) and recognition of taught objects."""
