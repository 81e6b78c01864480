# The flow family at small sizes on the preset's features, for the CPU demo and tests
# (`cospeech demo --config tiny_flow` trains it); generation options: `cospeech generate --steps
# --solver --guidance --window --overlap`.
seed_everything: 0
trainer:
  max_steps: 600
  gradient_clip_val: 1.0
  log_every_n_steps: 10
  check_val_every_n_epoch: 5
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {save_last: true}
model:
  network:                          # FlowGesture at small sizes: a rectified flow over motion
    class_path: flow
    init_args:
      in_dim: 427
      out_dim: 78
      dim: 64                       # transformer width
      layers: 3
      heads: 4
      radius: 16                    # frames either side each frame attends to, per layer
      ff_dim: 128
      conv_kernel: 5
      dropout: 0.1
      p_uncond: 0.1                 # clips trained without speech: classifier-free guidance
      p_seed: 0.5                   # clips trained with their first frames given as seed poses
      seed_frames: 15               # the most a window may continue from the one before
  loss: null                        # the family's: pose_mse on the predicted clean motion
  root_channels: 3
  lr: 1.0e-3
  weight_decay: 1.0e-6
  smoothing: [9, 3]                 # Savitzky-Golay window and order of generated motion
  normalize_motion: true            # the flow starts from unit Gaussian noise: z-scored motion
  teacher_forcing: 1.0              # no decoder to feed: a flow refuses anything else
data:
  root: null
  word_vectors: null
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
  batch_size: 8
  crop_frames: 120
  train_splits: [trn]               # val stays held out, to compare with the mean pose
  val_splits: [val]
  test_splits: [tst]
  stats_splits: [trn]               # the feature normalisation statistics (as the seed)
