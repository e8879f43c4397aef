# The default synthetic dataset that `make demo` generates into data/generated/demo/.
# Keys are the generator's (python -m vlgrasp.data.synthetic --help explains each).
seed: 0
scenes: 1200         # 852 train scenes: twice the scenes at the same number of steps
                     # lifted testA/testB/J@1 over 600 (README, training)
size: 224            # RefCOCO-layout image side, px
max_objects: 8
expressions: 3       # sentences per referred object
generic_expressions: 3  # + sentences per known object of a train scene that call it "object"
                        # or "thing", as the novel split does (landmarks too)
jacquard_every: 20   # one 1024² Jacquard render per 20 scenes (60 in all)
jacquard_size: 1024
cornell_every: 100   # one Cornell sample (640×480 + point cloud) per 100 scenes (12 in all)
