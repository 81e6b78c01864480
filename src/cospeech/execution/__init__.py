"""How the Tacotron2 family runs fast on a CPU: execution machinery, not a kind of part.

Fused and deferred LSTM cells (:mod:`~cospeech.execution.fused`,
:mod:`~cospeech.execution.deferred`), two-pass teacher forcing
(:mod:`~cospeech.execution.teacher_forced`), free-run buffers allocated once per sequence
(:mod:`~cospeech.execution.free_run`, :mod:`~cospeech.execution.gates`,
:mod:`~cospeech.execution.context_split`), fixed-weight products
(:mod:`~cospeech.execution.product`), seeded dropout masks (:mod:`~cospeech.execution.dropout`)
and int8 quantisation (:mod:`~cospeech.execution.quantize`). The Tacotron2 layers and the
attention variants' step runs use it; other families need none of it.
"""
