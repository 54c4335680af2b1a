"""Moved to :mod:`dextwist.evaluation.runner`; this alias keeps ``import dextwist.runner`` working."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("dextwist.evaluation.runner")
