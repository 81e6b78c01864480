# beat2_tacotron2 at small sizes, for the CPU and tests (`cospeech synthetic --layout beat2`
# writes a corpus it learns).
seed_everything: 0
trainer:
  max_steps: 300
  gradient_clip_val: 1.0
  log_every_n_steps: 10
  check_val_every_n_epoch: 5
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args: {save_last: true}
model:
  network:                          # Tacotron2Gesture at small sizes
    class_path: tacotron2
    init_args:
      in_dim: null                  # from the data: printed, and kept in the checkpoint
      out_dim: null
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
      inference_prenet_dropout: true
      attention:
        class_path: locality_constrained
        init_args: {attention_dim: 32, n_filters: 8, kernel_size: 31, window: 30}
  loss:                             # eqs. 6-8 of the paper: MSE + velocity MSE, decoder and postnet
    pose: {class_path: pose_mse, init_args: {channels: [null, -3]}}
    velocity: {class_path: velocity, init_args: {channels: [null, -3]}}
    root_pose: {class_path: pose_mse, init_args: {weight: 0.01, channels: [-3, null]}}
    root_velocity: {class_path: velocity, init_args: {weight: 0.01, channels: [-3, null]}}
  root_channels: 3
  lr: 3.0e-3
  weight_decay: 1.0e-6
  smoothing: [9, 3]                 # Savitzky-Golay window and order of generated motion
  normalize_motion: true            # small models learn much faster on z-scored motion
  # Scheduled sampling at 0: the decoder trains on its own previous outputs, so free-running
  # generation beats the mean pose within the demo's CPU budget (the preset feeds targets: 1.0).
  teacher_forcing: 0.0
data:
  root: null                        # the BEAT2 language folder (beat_english_v2.0.0/)
  word_vectors: null                # crawl-300d-2M.vec (fastText)
  smplx_model: null                 # SMPLX_NEUTRAL_2020.npz: BVH offsets (rotations need none)
  # BEAT2's WAVs are 16 kHz; at 30 fps that is 533 1/3 samples a frame, which would drift from
  # the motion by a frame a minute, so the features are computed from the audio resampled to
  # 24 kHz (800 samples a frame; the speech has nothing above 8 kHz). FFT sizes are for 24 kHz.
  sample_rate: 24000
  fps: 30
  speakers: null                    # every speaker; --config beat2_speaker2 for speaker 2 only
  features:
    extractors:
      - class_path: log_mel
        init_args: {n_mels: 64, n_fft: 2048}        # 85-ms windows
      - class_path: mfcc
        init_args: {n_mfcc: 40, n_mels: 64, n_fft: 2048}
      - class_path: frame_prosody   # each frame's intensity and YIN pitch: the seed's prosody
        init_args: {n_fft: 1024}    # (Praat's pitch 300 times a second) bounded preprocessing
      - class_path: transcript      # 300-d fastText vectors + laughter + silence, from TextGrids
        init_args: {dim: 300}
      - class_path: speaker
        init_args: {n_speakers: 30}                 # BEAT2's speaker ids run from 1 to 30
    zero: []
  representation:
    class_path: smplx_axis_angle    # axis-angle of the body, jaw and both hands, as BEAT2 stores
    init_args: {groups: [body, jaw, hands], expressions: 0, translation: true}
  batch_size: 8
  crop_frames: 60
  train_splits: [train]             # val stays held out, to compare with the mean pose
  val_splits: [val]
  test_splits: [test]
  stats_splits: [train]             # the feature normalisation statistics
