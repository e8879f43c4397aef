# paper_r50.yaml on several GPUs, as Language-Grasp was trained (§5.3: 4 GPUs): Lightning's DDP, one
# process per GPU.  The global batch stays the paper's 64 queries: 4 images × 4 queries per GPU × 4
# GPUs (× num_nodes — with more nodes lower data.batch_images to keep 64, or scale the learning
# rates).  Training shards come from Lightning's DistributedSampler; validation shards are disjoint
# and unpadded and the meters sum raw counts over ranks (vlgrasp.core.distributed), so val/* equals
# a one-GPU evaluation.  Unused parameters must be allowed: each stage trains only part of the model
# (the grasp stage leaves the grounding branches untouched).
# Several nodes: set trainer.num_nodes to the node count and launch this same command on every
# node under a cluster launcher (SLURM srun, or torchrun with MASTER_ADDR / MASTER_PORT /
# NODE_RANK set); Lightning reads the environment.
seed_everything: 0
trainer:
  accelerator: gpu
  devices: 4
  num_nodes: 1
  strategy: ddp_find_unused_parameters_true
  precision: auto           # bf16-mixed only where native and faster (vlgrasp.core.precision)
  gradient_clip_val: 0.1
  default_root_dir: runs/paper_r50_ddp
  log_every_n_steps: 50
  logger:
    - class_path: lightning.pytorch.loggers.CSVLogger
      init_args: {save_dir: runs/paper_r50_ddp, name: logs}
    - class_path: lightning.pytorch.loggers.TensorBoardLogger
      init_args: {save_dir: runs/paper_r50_ddp, name: tb}
  callbacks:
    - class_path: vlgrasp.langgrasp.lit.callbacks.EpochSummary
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint  # the best epoch by val/score
      init_args: {dirpath: runs/paper_r50_ddp/checkpoints, monitor: val/score, mode: max,
                  save_top_k: 1, filename: "best-{epoch:02d}"}
    # last.ckpt after every epoch (the resume point): a monitored checkpoint writes
    # its last.ckpt only when the monitored value improves (Lightning 2.6), and with
    # check_val_every_n_epoch > 1 an unmonitored one saves only after validation
    # unless told to save at every training epoch's end
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {dirpath: runs/paper_r50_ddp/checkpoints, save_last: true, save_top_k: 1,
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
  channels_last: true
data:
  data_root: data/generated/demo/refcoco
  dataset: synthetic
  batch_images: 4          # per GPU: 4 × 4 queries × 4 GPUs = 64 queries per step
  queries_per_image: 4
  eval_batch_images: 4
  num_workers: 4           # per GPU process
