# GENEA Challenge 2022, full body (the paper's FSH entry): 427 input features, 78 motion channels.
# Chang, Zhang & Kapadia, ICMI 2022. Completed (model, losses, training) by later releases.
features:
  extractors:
    - class_path: log_mel
      init_args: {n_mels: 64, n_fft: 4096}
    - class_path: mfcc
      init_args: {n_mfcc: 40, n_mels: 64, n_fft: 4096}
    - class_path: prosody
    - class_path: transcript        # 300-d fastText vectors + laughter + silence
      init_args: {dim: 300}         # word_vectors: path to crawl-300d-2M.vec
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
