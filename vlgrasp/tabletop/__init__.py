"""The PyBullet table-top shared by the dataset generator, LG-TAP's episodes, teaching's views
and the simulator: the object catalogue, the scene builder, the quiet pybullet import."""
