"""How the Tacotron2 family runs fast on a CPU: torch-only execution machinery, not a part.

Fused and deferred LSTM cells (:mod:`~cospeech.execution.fused`,
:mod:`~cospeech.execution.deferred`), free-run buffers (:mod:`~cospeech.execution.gates`,
:mod:`~cospeech.execution.context_split`), fixed-weight products
(:mod:`~cospeech.execution.product`), seeded dropout masks (:mod:`~cospeech.execution.dropout`)
and int8 quantisation (:mod:`~cospeech.execution.quantize`). It imports no family: the decoder's
runs that read the Tacotron2 decoder's layers live with it
(:mod:`cospeech.models.tacotron2.free_run`, :mod:`cospeech.models.tacotron2.teacher_forced`).
"""
