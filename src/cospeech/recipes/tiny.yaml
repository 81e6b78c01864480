# The preset's structure at small sizes, for the CPU demo and tests.
features:
  extractors:
    - {class_path: log_mel, init_args: {n_mels: 64, n_fft: 4096}}
    - {class_path: mfcc, init_args: {n_mfcc: 40, n_mels: 64, n_fft: 4096}}
    - {class_path: prosody}
    - {class_path: transcript, init_args: {dim: 300}}
    - {class_path: speaker, init_args: {n_speakers: 17}}
  zero: []
representation:
  class_path: expmap
  init_args:
    joints: [b_l_foot, b_l_leg, b_l_upleg, b_r_foot, b_r_leg, b_r_upleg,
             b_l_wrist, b_l_wrist_twist, b_l_forearm, b_l_arm_twist, b_l_arm, b_l_shoulder,
             b_r_wrist, b_r_wrist_twist, b_r_forearm, b_r_arm_twist, b_r_arm, b_r_shoulder,
             b_head, b_neck0, b_spine3, b_spine2, b_spine1, b_spine0, b_root]
    root: body_world
model:
  in_dim: 427
  out_dim: 78
  encoder_dim: 64
  prenet_dim: 32
  attention_rnn_dim: 128
  decoder_rnn_dim: 128
  postnet_channels: 64
  attention:
    class_path: locality_constrained
    init_args: {attention_dim: 32, n_filters: 8, kernel_size: 31, window: 30}
training:
  lr: 1.0e-3
  weight_decay: 1.0e-6
  batch_size: 16
  crop_frames: 120
