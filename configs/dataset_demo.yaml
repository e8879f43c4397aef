# The default synthetic dataset that `make demo` generates into data/generated/demo/.
# Keys are the generator's (python -m vlgrasp.data.synthetic --help explains each).
seed: 0
scenes: 600
size: 224            # RefCOCO-layout image side, px
max_objects: 8
expressions: 3       # sentences per referred object
jacquard_every: 10   # one 1024² Jacquard render per 10 scenes
jacquard_size: 1024
cornell_every: 50    # one Cornell sample (640×480 + point cloud) per 50 scenes
