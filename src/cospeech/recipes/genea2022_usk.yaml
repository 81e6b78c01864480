# GENEA Challenge 2022, upper body (the paper's USK entry): 427 input features, 57 motion channels.
features:
  extractors:
    - class_path: log_mel
      init_args: {n_mels: 64, n_fft: 4096}
    - class_path: mfcc
      init_args: {n_mfcc: 40, n_mels: 64, n_fft: 4096}
    - class_path: prosody
    - class_path: transcript
      init_args: {dim: 300}
    - class_path: speaker
      init_args: {n_speakers: 17}
  zero: []
representation:
  class_path: expmap
  init_args:
    joints: [b_l_wrist, b_l_wrist_twist, b_l_forearm, b_l_arm_twist, b_l_arm, b_l_shoulder,
             b_r_wrist, b_r_wrist_twist, b_r_forearm, b_r_arm_twist, b_r_arm, b_r_shoulder,
             b_head, b_neck0, b_spine3, b_spine2, b_spine1, b_spine0, b_root]
