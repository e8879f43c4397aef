# Peer baseline: the demo config (configs/demo.yaml) with GG-CNN (Morrison et al., 2018;
# vlgrasp.langgrasp.baselines.ggcnn) in place of the Language-Grasp grasp decoder, at the paper's filters
# (32, 16, 8); everything else, the grasp window and the verifier included, is the demo's.
# Input: depth + the referred box's region mask.
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  precision: auto           # bf16-mixed only where native and faster (vlgrasp.core.precision)
  gradient_clip_val: 0.5
  default_root_dir: runs/baseline_ggcnn/train
  log_every_n_steps: 10
  num_sanity_val_steps: 0
  limit_val_batches: 4       # val batches per epoch: 32 of the 77 val scenes (batches of 8)
  check_val_every_n_epoch: 4 # epochs 3, 7, …, 19: the visual and grounding stages' last among them
  enable_model_summary: false
  logger:
    - class_path: lightning.pytorch.loggers.CSVLogger
      init_args: {save_dir: runs/baseline_ggcnn/train, name: logs, flush_logs_every_n_steps: 20}
    - class_path: lightning.pytorch.loggers.TensorBoardLogger
      init_args: {save_dir: runs/baseline_ggcnn/train, name: tb}
  callbacks:
    - class_path: vlgrasp.langgrasp.lit.callbacks.EpochSummary
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint  # the best epoch by val/score
      init_args: {dirpath: runs/baseline_ggcnn/train/checkpoints, monitor: val/score, mode: max,
                  save_top_k: 1, filename: "best-{epoch:02d}"}
    # last.ckpt after every epoch (the resume point): a monitored checkpoint writes
    # its last.ckpt only when the monitored value improves (Lightning 2.6), and with
    # check_val_every_n_epoch > 1 an unmonitored one saves only after validation
    # unless told to save at every training epoch's end
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {dirpath: runs/baseline_ggcnn/train/checkpoints, save_last: true, save_top_k: 1,
                  filename: "{epoch:02d}",
                  save_on_train_epoch_end: true}
model:
  model:
    d_model: 128
    dropout: 0.0
    text: {freeze: true}
    visual: {backbone: tiny, num_layers: 2, nhead: 4, dim_feedforward: 512}
    fusion: {num_blocks: 4, nhead: 4, ffn_text: 256, ffn_visual: 256, visual_self_attention: false}
    decoder: {kind: ggcnn, filters: [32, 16, 8]}
    box_hidden: 128
    # Auxiliary per-token category / colour / size labels from every object of the image
    # (stands in for the detection pre-training of Language-Grasp's DETR branch; training only):
    # 11 synthetic categories + background, the 8 colours and 2 sizes of the world schema.
    attributes: {category: 12, color: 8, size: 2}
    # Re-frame the box from a full-resolution RGB-D crop around it (ours; see
    # vlgrasp.langgrasp.refinement.box_refiner): the stride-16 tokens choose the object, the crop frames it.
    refiner: {crop: 48, scale: 2.5, min_px: 40.0, width: 32, hidden: 256}
    # The grasp decoder on a 128² window twice the box's size, zoomed, pasted back (ours; see
    # vlgrasp.langgrasp.refinement.grasp_window); turned, scaled and moved at random in training, and in
    # evaluation the maps of 4 quarter-turned windows averaged.
    grasp_window: {size: 128, scale: 2.0, min_px: 48.0, test_turns: 4}
    # A grasp verifier (ours; see vlgrasp.langgrasp.refinement.grasp_verifier): a small CNN on a patch
    # turned to each candidate's axis says whether it is a grasp; post-processing tries 24
    # angles at the decoder's top Q peak and keeps the best (with the decoder's opening).
    verifier: {patch: 32, scale: 1.5, widths: [16, 32, 64, 64], hidden: 128, angles: 24, peaks: 1}
  # Visual pre-training first (ours): the visual branch and the attribute head alone, on turned
  # and mirrored images; then Language-Grasp's two stages (epochs of 852 train scenes).
  attribute_epochs: 12
  grounding_epochs: 8
  grasp_epochs: 2
  joint_epochs: 0
  lr: 0.001
  lr_backbone: 0.001
  lr_decoder: 0.002
  warmup_steps: 100
  grasp_queries: 48
  verifier_candidates: 32   # candidate grasps per object per step for the verifier
  loss_weights: {loss_l1: 5.0, loss_giou: 2.0, loss_center: 1.0, loss_attributes: 1.0,
                 loss_refine_l1: 5.0, loss_refine_giou: 2.0,
                 loss_quality: 1.0, loss_angle: 2.0, loss_width: 5.0,
                 loss_verify: 1.0, loss_verify_width: 5.0}
data:
  data_root: data/generated/demo/refcoco
  dataset: synthetic
  train_split: train
  val_split: val
  batch_images: 4
  queries_per_image: 8
  mirror_prob: 0.5          # mirror images, swapping left/right in their sentences
