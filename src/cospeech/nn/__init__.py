"""Pure-torch networks (no Lightning): the Tacotron2 encoder, decoder and postnet, attention."""
