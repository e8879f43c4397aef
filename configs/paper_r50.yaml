# Language-Grasp at paper size (§5.3): BERT-base (768-d) text branch, DETR-style ResNet-50 visual
# branch (frozen batch norm, stride 32, 4 encoder layers — Table IV), 6 dual cross-attention
# fusion blocks with 512 / 2048-wide feed-forward layers, a 6-layer grasp decoder (Table V),
# batch 64 queries, sentences of 40 tokens.  Pretrained parts come from local files (nothing
# is downloaded): text.bert_path a bert-base-uncased directory, visual.detr_path the official
# DETR checkpoint (detr-r50-e632da11.pth: backbone, input projection and the first encoder
# layers; the import reports every key it skips).  Set visual.detr_path to null here (on the
# command line: --model.model.visual.detr_path "") to start from visual.weights_path (a
# torchvision ResNet state dict) or from scratch.
# Depth ablations of Tables IV-V: --model.model.visual.num_layers {1,2,4,6,8} and
# --model.model.decoder.num_layers {1,2,4,6,8}.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  precision: auto           # bf16-mixed only where native and faster (vlgrasp.core.precision)
  gradient_clip_val: 0.1
  default_root_dir: runs/paper_r50
  log_every_n_steps: 50
  logger:
    - class_path: lightning.pytorch.loggers.CSVLogger
      init_args: {save_dir: runs/paper_r50, name: logs}
    - class_path: lightning.pytorch.loggers.TensorBoardLogger
      init_args: {save_dir: runs/paper_r50, name: tb}
  callbacks:
    - class_path: vlgrasp.langgrasp.lit.callbacks.EpochSummary
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint  # the best epoch by val/score
      init_args: {dirpath: runs/paper_r50/checkpoints, monitor: val/score, mode: max,
                  save_top_k: 1, filename: "best-{epoch:02d}"}
    # last.ckpt after every epoch (the resume point): a monitored checkpoint writes
    # its last.ckpt only when the monitored value improves (Lightning 2.6), and with
    # check_val_every_n_epoch > 1 an unmonitored one saves only after validation
    # unless told to save at every training epoch's end
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {dirpath: runs/paper_r50/checkpoints, save_last: true, save_top_k: 1,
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
  grounding_epochs: 60
  grasp_epochs: 20
  joint_epochs: 10
  lr: 0.0001
  lr_text: 0.00001
  lr_backbone: 0.00001
  weight_decay: 0.0001
  warmup_steps: 500
  cache_text: false
data:
  data_root: data/generated/demo/refcoco
  dataset: synthetic
  batch_images: 16
  queries_per_image: 4
  num_workers: 4
