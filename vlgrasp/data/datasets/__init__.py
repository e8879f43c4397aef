"""Readers of the benchmarks' on-disk formats: RefCOCO family, Flickr30K Entities, TransVG indices,
Cornell, Jacquard, and image files (`python -m vlgrasp.data.datasets NAME --show K`)."""
