"""LG-TAP's language side: an utterance as a three-phrase graph, the three symbol spaces, the DCGs
over them, their corpora and phrasings, and the trained models. `python -m vlgrasp.lgtap.language`
rebuilds the corpora."""
