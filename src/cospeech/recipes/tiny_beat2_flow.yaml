# beat2_flow at small sizes, for the CPU and tests (`cospeech synthetic --layout beat2` writes
# a corpus it learns); generation options: `cospeech generate --steps --solver --guidance`.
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
  network:                          # FlowGesture at small sizes: a rectified flow over motion
    class_path: flow
    init_args:
      in_dim: null                  # from the data: printed, and kept in the checkpoint
      out_dim: null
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
    class_path: smplx_rot6d         # 6D rotations of body, jaw and hands, 10 face coefficients
    init_args: {groups: [body, jaw, hands], expressions: 10, translation: true}
  batch_size: 8
  crop_frames: 120
  train_splits: [train]             # val stays held out, to compare with the mean pose
  val_splits: [val]
  test_splits: [test]
  stats_splits: [train]             # the feature normalisation statistics
