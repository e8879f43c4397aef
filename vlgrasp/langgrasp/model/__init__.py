"""The Language-Grasp networks: text and visual branches, stacked cross-attention fusion, box head,
depth grasp decoder, the attribute head, and their typed configuration."""
