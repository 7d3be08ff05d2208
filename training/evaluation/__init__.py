"""Evaluation in the paper's protocol, in its own room: `evalset` (a model run over a dataset: metrics per region,
predictions and maps), `regions` (what each reader reports, in the documented order), `tables` and `charts`
(one run and several side by side). The protocol of each kind of data (metrics, regions, resolution) is its
reader's (training.readers); the metrics are training.metrics, which the training loop logs too."""
