"""Moved to :mod:`dextwist.evaluation.bench`; this alias keeps ``import dextwist.bench`` working."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("dextwist.evaluation.bench")
