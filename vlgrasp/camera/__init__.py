"""A real camera's frames for the model: depth read in metres or refused (`depth`), intrinsics
and metric grasps in the camera frame (`intrinsics`), any resolution fitted to the model's input
and mapped back (`fit`), one frame through a predictor (`predict`: what `vlgrasp predict` runs),
and the picture of the answer (`picture`)."""
