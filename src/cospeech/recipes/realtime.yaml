# Live speech (no transcript) near the preset's sizes, with a bounded look-ahead: pose t is decided
# once the audio up to t + 67 ms is in (the features' frame rule one frame, the encoder one), so
# with 100-ms chunks the algorithmic latency is 167 ms. `cospeech stream` runs it; train with
#   cospeech fit --config realtime --data.root <GENEA 2022 dataset>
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
  network:                          # StreamingTacotron2: causal encoder, windowed look-ahead
    class_path: tacotron2_streaming
    init_args:
      in_dim: 85                          # log-mel 64 + prosody 4 + speaker 17
      out_dim: 78
      encoder_dim: 512                    # input prenet 2 x 512, 3 x Conv1d(k=5), LSTM 512 (one way)
      encoder_convolutions: 3
      encoder_kernel: 5
      prenet_dim: 256                     # decoder prenet 2 x 256, dropout 0.5
      # The preset's 1024-unit cells stream a 100-ms chunk in about 25 ms at p99 on 2 cores
      # (benchmarks/RESULTS.md): 768 keeps the real-time factor under 0.25 with a margin.
      attention_rnn_dim: 768              # attention LSTMCell
      decoder_rnn_dim: 768                # decoder LSTMCell
      postnet_channels: 512               # postnet: 5 x Conv1d(k=5), tanh, dropout 0.5; residual
      postnet_convolutions: 5
      postnet_kernel: 5
      p_attention_dropout: 0.1            # dropout on both cells' hidden and cell states
      p_decoder_dropout: 0.1
      inference_prenet_dropout: false     # deterministic: a stream gives the whole clip's frames
      encoder_lookahead: 1                # the first convolution reads one frame ahead
      postnet_lookahead: 0                # the postnet none
      attention:                          # location-sensitive, on frames [t - 30, t]
        class_path: locality_lookahead
        init_args: {attention_dim: 128, n_filters: 32, kernel_size: 31, window: 30, lookahead: 0}
  loss:                             # eqs. 6-8 of the paper: MSE + velocity MSE, decoder and postnet
    pose: {class_path: pose_mse, init_args: {channels: [null, -3]}}
    velocity: {class_path: velocity, init_args: {channels: [null, -3]}}
    root_pose: {class_path: pose_mse, init_args: {weight: 0.01, channels: [-3, null]}}
    root_velocity: {class_path: velocity, init_args: {weight: 0.01, channels: [-3, null]}}
  root_channels: 3
  lr: 1.0e-4                        # Adam (the module's optimizer)
  weight_decay: 1.0e-6
  teacher_forcing: 1.0              # the seed always feeds the target frame
  smoothing: null                   # Savitzky-Golay would wait 4 frames (133 ms) more
data:
  root: null                        # the GENEA 2022 dataset (trn/, val/, tst/)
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
  batch_size: 64
  crop_frames: 300
  train_splits: [trn, val]          # the seed trains on both
  val_splits: [val]
  test_splits: [tst]
  stats_splits: [trn]               # the feature normalisation statistics (as the seed)
