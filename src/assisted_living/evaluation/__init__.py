"""Offline evaluation: cross-validation (thesis chapter 5.1, :mod:`.crossval`), its metrics
(:mod:`.metrics`), the streaming twin of the online pipeline (a trained model run as
classifica runs it, :mod:`.streaming`) and the outputs (:mod:`.report`)."""
from .crossval import (DEFAULT_PROTOCOL, METHODS, PROTOCOLS, CrossValidationResult,
                       FeatureConfig, Fold, cross_validate, default_smooth_span, default_window,
                       make_folds, method_names, parse_label_map, sequence_features)
from .metrics import compute_metrics
from .report import (confusion_markdown, false_alarm_table, markdown_table, percent,
                     plot_confusion, split_table, write_results)
from .streaming import (LOST_TIMEOUT_S, at_model_rate, delivered_blocks, evaluate_model,
                        model_stream)
