# A second config over the tiny recipe: audio and speaker features only (no transcript), and an
# attention from a module of one's own (examples/wide_location.py, given with --import).
# Only what changes is stated; everything else stays the recipe's.
model:
  network:
    in_dim: 85                      # 64 mel + 4 prosody + 17 speaker
    attention:
      class_path: wide_location
      init_args: {kernel_size: 61}
data:
  features:
    extractors:
      - class_path: log_mel
        init_args: {n_mels: 64, n_fft: 4096}
      - class_path: prosody
      - class_path: speaker
        init_args: {n_speakers: 17}
