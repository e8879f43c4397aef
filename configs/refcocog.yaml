# RefCOCOg (split by umd: train / val / test; data.split_by google gives the google split,
# train / val, the Language-Grasp paper's val-g column).
# Language-Grasp's grounding model at paper size (the model section of paper_r50.yaml), trained for
# grounding only (these images have no depth or grasp labels: the paper's encoder analysis).
# Pretrained parts come from local files as there: text.bert_path, visual.detr_path (null:
# start the visual branch from visual.weights_path or from scratch).
# data.data_root holds refcocog/refs(umd).p, refcocog/instances.json and
# images/mscoco/images/train2014/COCO_train2014_*.jpg (the refer API layout).
# TransVG / ReSC indices instead: data.source: pth, with <ds>/<ds>_<split>.pth under
# data.index_root (default data_root; ds = unc, unc+, gref_umd, gref).
# The one value to set: --data.data_root (e.g. python train.py fit --config configs/refcocog.yaml
# --data.data_root /data/refer). Evaluate with
# python evaluate.py grounding --config configs/refcocog.yaml --ckpt C --split test --out DIR.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: auto           # bf16-mixed only where native and faster (vlgrasp.core.precision)
  gradient_clip_val: 0.1
  default_root_dir: runs/refcocog
  log_every_n_steps: 50
  logger:
    - class_path: lightning.pytorch.loggers.CSVLogger
      init_args: {save_dir: runs/refcocog, name: logs}
    - class_path: lightning.pytorch.loggers.TensorBoardLogger
      init_args: {save_dir: runs/refcocog, name: tb}
  callbacks:
    - class_path: vlgrasp.langgrasp.lit.callbacks.EpochSummary
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint  # the best epoch by val/score
      init_args: {dirpath: runs/refcocog/checkpoints, monitor: val/score, mode: max,
                  save_top_k: 1, filename: "best-{epoch:02d}"}
    # last.ckpt after every epoch (the resume point): a monitored checkpoint writes
    # its last.ckpt only when the monitored value improves (Lightning 2.6), and with
    # check_val_every_n_epoch > 1 an unmonitored one saves only after validation
    # unless told to save at every training epoch's end
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {dirpath: runs/refcocog/checkpoints, save_last: true, save_top_k: 1,
                  filename: "{epoch:02d}",
                  save_on_train_epoch_end: true}
model:
  model:
    d_model: 256
    dropout: 0.1
    text: {bert_path: pretrained/bert-base-uncased, max_len: 40, freeze: false}
    visual: {backbone: resnet50, norm: frozen_bn, num_layers: 4, nhead: 8,
             dim_feedforward: 2048, detr_path: pretrained/detr-r50-e632da11.pth}
    fusion: {num_blocks: 6, nhead: 8, ffn_text: 512, ffn_visual: 2048}
    decoder: {widths: [32, 64], d_model: 128, num_layers: 6, nhead: 8, dim_feedforward: 512}
    box_hidden: 256
  grounding_epochs: 90
  grasp_epochs: 0
  joint_epochs: 0
  lr: 0.0001
  lr_text: 0.00001
  lr_backbone: 0.00001
  weight_decay: 0.0001
  warmup_steps: 500
  cache_text: false
data:
  data_root: data/benchmarks/refer
  dataset: refcocog
  split_by: umd
  source: native
  train_split: train
  val_split: val
  test_split: test
  batch_images: 16
  queries_per_image: 4
  eval_batch_images: 16
  num_workers: 4
  cache_images: false   # COCO / Flickr splits do not fit in memory as decoded tensors
