# The realtime recipe at small sizes, for the CPU demo and tests
# (`cospeech demo --config tiny_realtime`; then `cospeech stream`).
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
  network:                          # StreamingTacotron2 at small sizes
    class_path: tacotron2_streaming
    init_args:
      in_dim: 85
      out_dim: 78
      encoder_dim: 64
      encoder_convolutions: 3
      encoder_kernel: 5
      prenet_dim: 32
      attention_rnn_dim: 128
      decoder_rnn_dim: 128
      postnet_channels: 64
      postnet_convolutions: 5
      postnet_kernel: 5
      p_attention_dropout: 0.1
      p_decoder_dropout: 0.1
      inference_prenet_dropout: false
      encoder_lookahead: 1
      postnet_lookahead: 0
      attention:
        class_path: locality_lookahead
        init_args: {attention_dim: 32, n_filters: 8, kernel_size: 31, window: 30, lookahead: 0}
  loss:                             # eqs. 6-8 of the paper: MSE + velocity MSE, decoder and postnet
    pose: {class_path: pose_mse, init_args: {channels: [null, -3]}}
    velocity: {class_path: velocity, init_args: {channels: [null, -3]}}
    root_pose: {class_path: pose_mse, init_args: {weight: 0.01, channels: [-3, null]}}
    root_velocity: {class_path: velocity, init_args: {weight: 0.01, channels: [-3, null]}}
  root_channels: 3
  lr: 3.0e-3
  weight_decay: 1.0e-6
  smoothing: null                   # Savitzky-Golay would wait 4 frames (133 ms) more
  normalize_motion: true            # small models learn much faster on z-scored motion
  # Scheduled sampling at 0: the decoder trains on its own previous outputs, so free-running
  # generation beats the mean pose within the demo's CPU budget (the preset feeds targets: 1.0).
  teacher_forcing: 0.0
data:
  root: null
  features:                         # audio only: live speech has no transcript
    extractors:
      - class_path: log_mel         # window 2048 at 44.1 kHz: it reads 23 ms ahead
        init_args: {n_mels: 64, n_fft: 2048}
      - class_path: frame_prosody   # intensity and YIN pitch from each frame's own window
        init_args: {n_fft: 2048}
      - class_path: speaker
        init_args: {n_speakers: 17}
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
  crop_frames: 60
  train_splits: [trn]               # val stays held out, to compare with the mean pose
  val_splits: [val]
  test_splits: [tst]
  stats_splits: [trn]               # the feature normalisation statistics (as the seed)
