"""Offline perception tooling: dataset generation, training and evaluation (never imported at run time).

The runtime stages live one level up (``deburr_env.perception``); everything
here makes data for them, trains their weights or scores them:

* :mod:`.dataset`: rendered home views with COCO annotations, procedural mask sets;
* :mod:`.make_dataset`: ``deburr-make-seg-data``;
* :mod:`.train_segmenter`, :mod:`.train_reconstructor`: ``deburr-train-*``;
* :mod:`.evaluate_segmentation`, :mod:`.evaluate_matching`: ``deburr-eval-*``.
"""
