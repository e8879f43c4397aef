"""PyBullet-rendered table-top dataset in the RefCOCO, Jacquard and Cornell formats."""
