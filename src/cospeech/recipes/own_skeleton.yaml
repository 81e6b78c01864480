# An overlay for motion capture on a skeleton of your own (any names, any joint count):
#   cospeech fit --config tiny --config own_skeleton --data.root DIR
# It keeps the recipe before it and changes what is GENEA's in it: every joint with rotation
# channels but fingers and end joints, the root translation from the hierarchy's root, and the
# network's sizes from the data (printed at the start of the run and stored in the checkpoint).
model:
  network:
    init_args:
      out_dim: null
data:
  representation:
    init_args:
      joints: null
      exclude: ["*End", "*_end", "*_null", "*Nub", "*Site",
                "*Finger*", "*Thumb*", "*Index*", "*Middle*", "*Ring*", "*Pinky*"]
      root: auto
