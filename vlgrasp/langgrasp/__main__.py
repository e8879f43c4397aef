"""`python -m vlgrasp.langgrasp CONFIG.yaml [CONFIG.yaml ...]`: the parameter counts of each
training config's model, one JSON line a config (`param_count.parameter_counts` of
`param_count.paper_model`: BERT from its config, no weight file read)."""

from __future__ import annotations

import argparse
import json
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m vlgrasp.langgrasp",
        description="Parameter counts of Language-Grasp per part, for the model of each "
                    "training YAML, built without any weight file.")
    p.add_argument("configs", nargs="*", metavar="CONFIG",
                   help="training YAML (e.g. configs/paper_r50.yaml)")
    args = p.parse_args(argv)
    from vlgrasp.langgrasp.param_count import paper_model, parameter_counts

    for config in args.configs:
        print(json.dumps({"config": config, **parameter_counts(paper_model(config))}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
