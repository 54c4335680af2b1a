"""Moved to :mod:`dextwist.evaluation.peer`; this alias keeps ``import dextwist.peer`` working."""

import importlib
import sys

sys.modules[__name__] = importlib.import_module("dextwist.evaluation.peer")
