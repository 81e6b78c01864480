# The flow family on the GENEA 2022 full-body data with the preset's 427 input features and
# representation, trained with the same step budget as genea2022_fsh, so the two compare.
seed_everything: 1234
trainer:
  max_steps: 25000                  # the paper: 20-30k iterations
  gradient_clip_val: 1.0
  log_every_n_steps: 50
  check_val_every_n_epoch: 20
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {save_last: true, every_n_train_steps: 1000, save_top_k: -1}
model:
  network:                          # FlowGesture at full size (its defaults)
    class_path: flow
    init_args:
      in_dim: 427
      out_dim: 78
      dim: 256
      layers: 6
      heads: 4
      radius: 32                    # about a second either side, per layer
      ff_dim: 1024
      conv_kernel: 5
      dropout: 0.1
      p_uncond: 0.1                 # classifier-free guidance
      p_seed: 0.5                   # seed poses, for windowed generation
      seed_frames: 30
  loss: null                        # the family's: pose_mse on the predicted clean motion
  root_channels: 3
  lr: 2.0e-4                        # Adam (the module's optimizer)
  weight_decay: 1.0e-6
  teacher_forcing: 1.0
  smoothing: [9, 3]                 # as the preset, so the two compare on the same post-processing
  normalize_motion: true            # the flow starts from unit Gaussian noise
data:
  root: null                        # the GENEA 2022 dataset (trn/, val/, tst/)
  word_vectors: null                # crawl-300d-2M.vec (fastText)
  features:
    extractors:
      - class_path: log_mel
        init_args: {n_mels: 64, n_fft: 4096}
      - class_path: mfcc
        init_args: {n_mfcc: 40, n_mels: 64, n_fft: 4096}
      - class_path: prosody
      - class_path: transcript      # 300-d fastText vectors + laughter + silence
        init_args: {dim: 300}
      - class_path: speaker
        init_args: {n_speakers: 17}
    # The seed's released scripts zero these two groups; the paper (and this preset) use them:
    zero: []
  representation:
    class_path: expmap
    init_args:
      joints: [b_l_foot, b_l_leg, b_l_upleg, b_r_foot, b_r_leg, b_r_upleg,
               b_l_wrist, b_l_wrist_twist, b_l_forearm, b_l_arm_twist, b_l_arm, b_l_shoulder,
               b_r_wrist, b_r_wrist_twist, b_r_forearm, b_r_arm_twist, b_r_arm, b_r_shoulder,
               b_head, b_neck0, b_spine3, b_spine2, b_spine1, b_spine0, b_root]
      root: body_world
  batch_size: 64
  crop_frames: 300
  train_splits: [trn, val]          # the seed trains on both
  val_splits: [val]
  test_splits: [tst]
  stats_splits: [trn]               # the feature normalisation statistics (as the seed)
