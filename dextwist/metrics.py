"""Moved to :mod:`dextwist.evaluation.metrics`; this alias keeps ``import dextwist.metrics`` working."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("dextwist.evaluation.metrics")
