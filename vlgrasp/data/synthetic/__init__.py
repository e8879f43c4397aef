"""The PyBullet-rendered table-top dataset, written in the RefCOCO, Jacquard and Cornell formats:
scenes, grasp labels, referring expressions and their phrasing grammars
(`python -m vlgrasp.data.synthetic`)."""
