"""Language-Grasp (Wang et al., *Multi-modal interaction with transformers*): the networks
(`model`), our refinements of its answer (`refinement`), post-processing, the one query path
(`query`; `predictor` loads a checkpoint for it, without Lightning), its confidence, Lightning
training (`lit`), evaluation protocols (`evaluate`), and the peer baselines (`baselines`)."""
