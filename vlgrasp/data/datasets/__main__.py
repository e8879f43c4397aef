"""`python -m vlgrasp.data.datasets NAME ...`: inspect a benchmark folder with its reader.

    python -m vlgrasp.data.datasets refcoco --data-root R \\
        --dataset refcoco|refcoco+|refcocog|synthetic [--split-by unc] [--split train] \\
        [--image-root I] [--show 3]
    python -m vlgrasp.data.datasets transvg --index-root R --dataset refcoco [--split-by unc] \\
        [--split val] [--show 3]
    python -m vlgrasp.data.datasets jacquard --root R
    python -m vlgrasp.data.datasets cornell --root R

`refcoco` prints the refs / sentences / images counts of one split and its first `--show`
samples; `transvg` the entry and image counts of one TransVG ``<ds>_<split>.pth`` index (images
not needed) and its first samples; `jacquard` the object, sample and grasp counts of a root;
`cornell` the sample, folder and rectangle counts.  A folder that is not the layout exits 1
with a one-line error.
"""

from __future__ import annotations

import argparse
import sys

from vlgrasp.data.datasets.cornell import CornellDataset, read_cornell_rects
from vlgrasp.data.datasets.jacquard import JacquardDataset, read_jacquard_grasps
from vlgrasp.data.datasets.pth_index import INDEX_NAMES, PthIndexDataset
from vlgrasp.data.datasets.refcoco import ReferDataset

PROG = "python -m vlgrasp.data.datasets"


def _describe(sample: dict) -> str:
    box = ", ".join(f"{v:g}" for v in sample["box_xywh"])
    return (f"ref_id={sample['ref_id']} sent_id={sample['sent_id']} {sample['category']} "
            f"box=[{box}] grasps={len(sample['grasps'])} image={sample['image_path']}\n"
            f"    {sample['sentence']!r}")


def _refcoco(args: argparse.Namespace) -> int:
    """Print the refs / sentences / images counts of one split and its first few samples."""
    try:
        data = ReferDataset(args.data_root, args.dataset, args.split_by, args.split,
                            args.image_root)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(f"{args.dataset} ({args.split_by}) {args.split}: {len(data.refs)} refs, "
          f"{len(data)} sentences, {len(data.image_ids)} images")
    for i in range(min(args.show, len(data))):
        print(f"[{i}] {_describe(data[i])}")
    return 0


def _transvg(args: argparse.Namespace) -> int:
    """Print the entry and image counts of one TransVG index and its first few samples."""
    try:
        data = PthIndexDataset(args.data_root or args.index_root, args.dataset,
                               args.split_by, args.split, index_root=args.index_root,
                               check_images=False)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    images = len({s["image_id"] for s in data.samples})
    print(f"{data.path}: {len(data)} entries, {images} images")
    for i in range(min(args.show, len(data))):
        print(f"[{i}] {_describe(data[i])}")
    return 0


def _jacquard(args: argparse.Namespace) -> int:
    """Print the object, sample and grasp counts of a Jacquard root."""
    try:
        data = JacquardDataset(args.root)
        grasps = sum(len(read_jacquard_grasps(s["grasps_path"])) for s in data.samples)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    print(f"{args.root}: {len(data.objects)} objects, {len(data)} samples, {grasps} grasps")
    return 0


def _cornell(args: argparse.Namespace) -> int:
    """Print the sample, folder and rectangle counts of a Cornell root."""
    try:
        data = CornellDataset(args.root)
        pos = [read_cornell_rects(s["pos_path"]) for s in data.samples]
        neg = [read_cornell_rects(s["neg_path"]) for s in data.samples]
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    folders = len({s["pos_path"].parent for s in data.samples})
    skipped = sum(n for _, n in pos + neg)
    print(f"{args.root}: {len(data)} samples in {folders} folders, "
          f"{sum(len(r) for r, _ in pos)} positive and {sum(len(r) for r, _ in neg)} negative "
          f"rectangles, {skipped} NaN rectangles skipped")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description="Inspect a benchmark folder: counts and a few samples.")
    subs = parser.add_subparsers(dest="name", metavar="NAME", required=True)

    p = subs.add_parser(
        "refcoco", help="a RefCOCO-layout dataset (RefCOCO, RefCOCO+, RefCOCOg, synthetic)",
        description="Inspect a RefCOCO-layout dataset (refer API files: "
                    "<data-root>/<dataset>/refs(<split-by>).p and instances.json, images under "
                    "<data-root>/images/ or <data-root>/images/mscoco/images/train2014/).")
    p.add_argument("--data-root", required=True, help="folder holding <dataset>/ and images/")
    p.add_argument("--dataset", required=True,
                   help="refcoco, refcoco+, refcocog or synthetic")
    p.add_argument("--split-by", default="unc", help="unc, umd or google (default: unc)")
    p.add_argument("--split", default="train",
                   help="train, val, testA, testB, test or novel, as the dataset has them")
    p.add_argument("--image-root", default=None, help="explicit image folder (optional)")
    p.add_argument("--show", type=int, default=3, help="samples to print (default: 3)")
    p.set_defaults(run=_refcoco)

    p = subs.add_parser(
        "transvg", help="a TransVG / ReSC split index (<ds>/<ds>_<split>.pth)",
        description="Count one TransVG index, <index-root>/<ds>/<ds>_<split>.pth (ds: unc, "
                    "unc+, gref, gref_umd, referit, flickr), without its images.")
    p.add_argument("--index-root", required=True, help="folder holding unc/, unc+/, ...")
    p.add_argument("--data-root", default=None,
                   help="where the image paths shown point (TransVG's ln_data; default: the "
                        "index root); the images need not exist")
    known = sorted({d for d, _ in INDEX_NAMES})
    p.add_argument("--dataset", required=True, help=", ".join(known))
    p.add_argument("--split-by", default="unc",
                   help="unc, umd or google (default: unc; not for referit / flickr30k)")
    p.add_argument("--split", default="val", help="train, val, testA, testB or test")
    p.add_argument("--show", type=int, default=3, help="samples to print (default: 3)")
    p.set_defaults(run=_transvg)

    p = subs.add_parser(
        "jacquard", help="a Jacquard-layout root",
        description="Count a Jacquard-layout root: <root>/<obj>/<n>_<obj>_RGB.png, "
                    "_perfect_depth.tiff, _stereo_depth.tiff, _mask.png, _grasps.txt "
                    "(x;y;theta_deg;w;h).")
    p.add_argument("--root", required=True, help="folder holding one folder per object")
    p.set_defaults(run=_jacquard)

    p = subs.add_parser(
        "cornell", help="a Cornell-layout root",
        description="Count a Cornell-layout root: <root>/<nn>/pcdNNNNr.png, pcdNNNN.txt, "
                    "pcdNNNNd.tiff, pcdNNNNcpos.txt, pcdNNNNcneg.txt.")
    p.add_argument("--root", required=True, help="folder holding the 01/, 02/, ... folders")
    p.set_defaults(run=_cornell)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
